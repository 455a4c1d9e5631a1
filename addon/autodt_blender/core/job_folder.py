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

import array
import json
import os

from . import npy
from .shapes import ShapeData

SPEC_NAME = "job.json"
LOG_NAME = "worker.log"


def write_set(folder, prefix, data):
    shapes = array.array("f")
    for shape in data.shapes:
        shapes.extend(shape)
    npy.write(os.path.join(folder, f"{prefix}.npy"), shapes, (len(data.shapes), data.vertex_count, 3))
    npy.write(os.path.join(folder, f"{prefix}_faces.npy"), data.faces, (len(data.faces) // 3, 3))
    return {"label": data.label, "names": data.names}


def read_set(folder, prefix, description):
    coords, shape = npy.read(os.path.join(folder, f"{prefix}.npy"))
    faces, _ = npy.read(os.path.join(folder, f"{prefix}_faces.npy"))
    n, v = shape[0], shape[1]
    shapes = [coords[i * v * 3:(i + 1) * v * 3] for i in range(n)]
    return ShapeData(description["label"], description["names"], shapes, faces)


def write_job(folder, source, target, model_dir, options, resume=True):
    """Writes a job folder (created if needed) for training `source` -> `target` into model_dir with the
    resolved configuration `options` (a dict)."""
    os.makedirs(folder, exist_ok=True)
    spec = {
        "model_dir": os.path.abspath(model_dir),
        "options": options,
        "resume": resume,
        "source": write_set(folder, "source", source),
        "target": write_set(folder, "target", target),
    }
    tmp = os.path.join(folder, SPEC_NAME + ".tmp")
    with open(tmp, "w") as f:
        json.dump(spec, f, indent=1)
    os.replace(tmp, os.path.join(folder, SPEC_NAME))


def read_job(folder):
    """(spec dict, source ShapeData, target ShapeData); OSError, ValueError or KeyError when damaged."""
    with open(os.path.join(folder, SPEC_NAME)) as f:
        spec = json.load(f)
    return spec, read_set(folder, "source", spec["source"]), read_set(folder, "target", spec["target"])


def read_model_dir(folder):
    with open(os.path.join(folder, SPEC_NAME)) as f:
        return json.load(f)["model_dir"]
