"""The job folder: how a host hands a training job to the worker process (see worker.py).

The host writes both sets and the resolved training configuration into a fresh folder; the worker
reads them back. Nothing here starts or watches a process (see worker_process.py).

    job.json                   {"model_dir", "options", "resume", "source": {...}, "target": {...}}
                               options: the resolved configuration (every key, from the preset and
                               the overrides), passed to training as it is
    source.npy, target.npy     float32 [N, V, 3] coordinates
    source_faces.npy, ...      int32 [F, 3] triangles
    worker.log                 the worker's stderr (written by the process that runs it)
"""

import json
import os

from . import npy, slices
from .shapes import ShapeData

SPEC_NAME = "job.json"
LOG_NAME = "worker.log"


def write_set(folder, prefix, data):
    return slices.finish(write_set_slices(folder, prefix, data))


def write_set_slices(folder, prefix, data):
    """Generator (core/slices.py): writes the set's arrays, a shape per step; returns its description."""
    yield from npy.write_slices(os.path.join(folder, f"{prefix}.npy"), data.shapes, "f",
                                (len(data.shapes), data.vertex_count, 3))
    npy.write(os.path.join(folder, f"{prefix}_faces.npy"), data.faces, (len(data.faces) // 3, 3))
    return {"label": data.label, "names": data.names}


def read_set(folder, prefix, description):
    return slices.finish(read_set_slices(folder, prefix, description))


def read_set_slices(folder, prefix, description):
    """Generator (core/slices.py): reads a set written by write_set, a few shapes per step; returns its
    ShapeData."""
    shapes, _ = yield from npy.read_rows_slices(os.path.join(folder, f"{prefix}.npy"))
    faces, _ = npy.read(os.path.join(folder, f"{prefix}_faces.npy"))
    return ShapeData(description["label"], description["names"], shapes, faces)


def write_job(folder, source, target, model_dir, options, resume=True):
    """Writes a job folder (created if needed) for training `source` -> `target` into model_dir with the
    resolved configuration `options` (a dict)."""
    slices.finish(write_job_slices(folder, source, target, model_dir, options, resume))


def write_job_slices(folder, source, target, model_dir, options, resume=True):
    """Generator (core/slices.py): write_job a shape per step, job.json last."""
    os.makedirs(folder, exist_ok=True)
    spec = {
        "model_dir": os.path.abspath(model_dir),
        "options": options,
        "resume": resume,
        "source": (yield from write_set_slices(folder, "source", source)),
        "target": (yield from write_set_slices(folder, "target", target)),
    }
    write_spec(os.path.join(folder, SPEC_NAME), spec)


def write_spec(path, spec):
    """Writes a folder's JSON spec whole or not at all (a worker reads a folder only once it has one)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(spec, f, indent=1)
    os.replace(tmp, path)


def read_job(folder):
    """(spec dict, source ShapeData, target ShapeData); OSError, ValueError or KeyError when damaged."""
    with open(os.path.join(folder, SPEC_NAME)) as f:
        spec = json.load(f)
    return spec, read_set(folder, "source", spec["source"]), read_set(folder, "target", spec["target"])


def read_model_dir(folder):
    with open(os.path.join(folder, SPEC_NAME)) as f:
        return json.load(f)["model_dir"]
