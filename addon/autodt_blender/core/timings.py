"""How long training took on this computer, kept beside the models (timings.json), so that the
panel's preset hints say what training these sets is likely to take instead of a guess: each
finished training adds the preset, the sets' sizes and its seconds; an estimate scales the nearest
run of the same preset by the work (shapes times vertices of both sets). Needs no bpy."""

import json
import os

FILE_NAME = "timings.json"
#: The runs kept (the latest).
KEPT = 200


def sizes(source, target):
    """(source shapes, source vertices, target shapes, target vertices) of two ShapeData."""
    return len(source), source.vertex_count, len(target), target.vertex_count


def _work(size):
    return size[0] * size[1] + size[2] * size[3]


def _runs(models_dir):
    try:
        with open(os.path.join(models_dir, FILE_NAME)) as f:
            runs = json.load(f)
    except (OSError, ValueError):
        return []
    return [r for r in runs if isinstance(r, dict) and {"preset", "sizes", "seconds"} <= r.keys()] \
        if isinstance(runs, list) else []


def record(models_dir, preset, size, seconds):
    """Adds a finished training's time (written beside and renamed, so a reader never sees half a file)."""
    runs = _runs(models_dir) + [{"preset": preset, "sizes": list(size), "seconds": round(seconds, 1)}]
    os.makedirs(models_dir, exist_ok=True)
    path = os.path.join(models_dir, FILE_NAME)
    with open(path + ".tmp", "w") as f:
        json.dump(runs[-KEPT:], f)
    os.replace(path + ".tmp", path)


def estimate(models_dir, preset, size):
    """(seconds, measured) for training sets of `size` with `preset`: measured is True when a run had
    these very sizes (its time), False when the nearest run's time is scaled by the work; None when
    this preset was never timed here."""
    runs = [r for r in _runs(models_dir) if r["preset"] == preset]
    if not runs or size is None:
        return None
    same = [r for r in runs if tuple(r["sizes"]) == tuple(size)]
    if same:
        return same[-1]["seconds"], True
    nearest = min(runs, key=lambda r: abs(_work(r["sizes"]) - _work(size)))
    return nearest["seconds"] * _work(size) / max(1, _work(nearest["sizes"])), False
