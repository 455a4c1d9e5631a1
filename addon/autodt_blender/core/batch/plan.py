"""The plan of a batch: one training per pair, one transfer per (pair, animation of its source), each
transfer depending on its pair's training; and what is done already.

A pair's model folder is the add-on's cache folder for its sets and resolved options
(core/cache.py: `<source>-to-<target>-<preset>-<key>`), so a model that exists is reused and a
half-trained one resumed, whoever trained it. Results go under `<results>/<source>-to-<target>/`:
`training.json` (what training said), and per animation a folder of OBJs and `<animation>.json`,
written last, naming the model key and the animation's digest: a transfer is done when its record
names the current ones, so a restarted batch does only what is missing, and a changed animation or
model is transferred again.
"""

import hashlib
import json
import os
import re
from dataclasses import dataclass

from .. import cache
from .description import BatchError

#: What a set's files may be (the CLI's mesh readers).
MESH_EXTENSIONS = (".obj", ".off", ".ply", ".stl")


@dataclass(frozen=True)
class TrainTask:
    id: str                      # "tube->bar"
    cli: str                     # the autodt CLI
    model: str                   # the model folder
    key: str                     # the cache key (sets and every resolved hyperparameter)
    train_args: tuple            # `autodt train` arguments but --model, --resume, --json
    record: str                  # results/<pair>/training.json
    threads: int


@dataclass(frozen=True)
class TransferTask:
    id: str                      # "tube->bar/swim"
    pair: str                    # its training's id
    cli: str
    model: str
    model_key: str
    input: str                   # the animation: a folder of frames or one mesh file
    digest: str                  # the animation's files
    output: str                  # results/<pair>/<animation>/
    record: str                  # results/<pair>/<animation>.json
    threads: int


@dataclass(frozen=True)
class Plan:
    description: object          # the Description
    trainings: tuple             # TrainTask, in the description's pair order
    transfers: tuple             # TransferTask, grouped by pair

    def transfers_of(self, pair_id):
        return [t for t in self.transfers if t.pair == pair_id]


def make_plan(description, resolve_options, cli):
    """The Plan of a Description whose sets are files (BatchError for a set of a .blend).
    resolve_options(dict) -> dict is the native module's (the same resolution as the add-on's, so
    keys agree); it raises for an unknown override, which the caller reports. cli: the autodt
    executable the tasks run."""
    d, t = description, description.training
    for c in d.characters.values():
        for ref in [c.examples, *c.animations.values()]:
            if ref.in_scene:
                raise BatchError(f"{d.path}: {ref.key}: {ref.describe()} is a set of a .blend: run this description "
                                 f"in Blender (scripts/batch_transfer.py -- --batch FILE)")
    options = resolve_options({"preset": t.preset, "seed": t.seed, "threads": t.threads, **t.overrides})
    overrides = []
    for key, value in t.overrides.items():
        overrides += ["--set", f"{key}={value}"]
    digests = {name: SetDigest(set_digest(c.examples.path), c.rest) for name, c in d.characters.items()}
    trainings, transfers = [], []
    for source, target in d.pairs:
        pair_id = f"{source}->{target}"
        key = cache.model_key(digests[source], digests[target], options)
        model = cache.model_folder(d.models, source, target, t.preset, key)
        results = os.path.join(d.results, f"{source}-to-{target}")
        s, g = d.characters[source], d.characters[target]
        args = ("--source", s.examples.path, "--target", g.examples.path, "--rest-source", str(s.rest),
                "--rest-target", str(g.rest), "--preset", t.preset, "--seed", str(t.seed), "--threads",
                str(t.threads), *overrides)
        trainings.append(TrainTask(pair_id, cli, model, key, args, os.path.join(results, "training.json"), t.threads))
        for name, ref in s.animations.items():
            transfers.append(TransferTask(f"{pair_id}/{name}", pair_id, cli, model, key, ref.path,
                                          set_digest(ref.path), os.path.join(results, name),
                                          os.path.join(results, f"{name}.json"), t.threads))
    return Plan(d, tuple(trainings), tuple(transfers))


class SetDigest:
    """A set as the cache key sees it (core/cache.py asks each set for digest()): its files' digest
    and, when it is not the first, the rest shape training is told to use."""

    def __init__(self, files_digest, rest):
        self.files_digest, self.rest = files_digest, rest

    def digest(self):
        return self.files_digest if self.rest in (0, "") else f"{self.files_digest} rest={self.rest}"


def set_files(path):
    """The mesh files of a set, in the CLI's natural order (`2.obj` before `10.obj`); one file as itself."""
    if not os.path.isdir(path):
        return [path]
    names = [n for n in os.listdir(path) if n.lower().endswith(MESH_EXTENSIONS)]
    return [os.path.join(path, n) for n in sorted(names, key=natural_key)]


def natural_key(name):
    return [(0, int(part), "") if part.isdigit() else (1, 0, part) for part in re.split(r"(\d+)", name) if part]


def set_digest(path):
    """Hex digest of a set's file names and bytes: equal digests, the same set for training. A file that
    cannot be read is left for the task to report (the CLI names it), so it only makes the digest
    differ."""
    h = hashlib.sha256(b"autodt-batch-set 1\n")
    for file in set_files(path):
        h.update(f"{os.path.basename(file)}\n".encode())
        try:
            with open(file, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
        except OSError as error:
            h.update(f"unreadable {error.errno}\n".encode())
    return h.hexdigest()


def read_record(path):
    """The JSON record at path, or None when there is none (or it is damaged: the task runs again)."""
    try:
        with open(path, encoding="utf-8") as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def training_done(task):
    """The record of the task's finished training when it names this model and the model is there."""
    record = read_record(task.record)
    if record and record.get("key") == task.key and os.path.isfile(os.path.join(task.model, "manifest.json")):
        return record
    return None


def transfer_done(task):
    """The record of the task's transfer when it names this model and animation and its output is there."""
    record = read_record(task.record)
    if record and record.get("model_key") == task.model_key and record.get("digest") == task.digest \
            and os.path.isdir(task.output):
        return record
    return None
