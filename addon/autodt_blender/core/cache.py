"""Trained models cached by what they were trained on: the same sets and options give the same key,
so training again with nothing changed reuses the model folder."""

import hashlib
import json
import os
import re

#: Bump when the meaning of a cached model changes without a change in its inputs.
CACHE_VERSION = 1


def model_key(source, target, options):
    """Hex digest of both sets' coordinates and faces and the training options (a dict)."""
    h = hashlib.sha256()
    h.update(f"autodt-model-cache {CACHE_VERSION}\n".encode())
    for data in (source, target):
        h.update(f"{len(data.shapes)} {data.vertex_count}\n".encode())
        h.update(data.faces.tobytes())
        for shape in data.shapes:
            h.update(shape.tobytes())
    h.update(json.dumps(options, sort_keys=True).encode())
    return h.hexdigest()


def model_folder(models_dir, source_label, target_label, key):
    """A readable, unique folder name: "<source>-to-<target>-<key prefix>" under models_dir."""
    return os.path.join(models_dir, f"{clean_name(source_label)}-to-{clean_name(target_label)}-{key[:12]}")


def clean_name(text):
    """text as a short file name part: letters, digits, '_', '.', '-' (at most 40)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")[:40] or "set"

