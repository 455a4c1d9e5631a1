"""Trained models cached by what they were trained on: the same sets and options give the same key,
so training again with nothing changed reuses the model folder."""

import hashlib
import json
import os
import re

#: Bump when the meaning of a cached model changes without a change in its inputs. 2: the key is made
#: of each set's digest (ShapeData.digest), which the frame reader computes off Blender's main thread.
CACHE_VERSION = 2
#: The presets as the panel names them.
PRESET_TITLES = {"fast": "Fast", "paper": "Paper", "tiny": "Tiny"}


def model_key(source, target, options):
    """Hex digest of both sets (their digests: coordinates and faces) and the training options (a dict)."""
    h = hashlib.sha256()
    h.update(f"autodt-model-cache {CACHE_VERSION}\n".encode())
    for data in (source, target):
        h.update(f"{data.digest()}\n".encode())
    h.update(json.dumps(options, sort_keys=True).encode())
    return h.hexdigest()


def model_folder(models_dir, source_label, target_label, preset, key):
    """A readable, unique folder name: "<source>-to-<target>-<preset>-<key prefix>" under models_dir."""
    return os.path.join(models_dir, f"{clean_name(source_label)}-to-{clean_name(target_label)}-{clean_name(preset)}-"
                                    f"{key[:12]}")


def model_name(folder):
    """How a model folder reads in the panel: its sets and preset without the key
    ("Tube-to-Bar-tiny-0123456789ab" -> "Tube to Bar, Tiny"; a folder named otherwise, as it is)."""
    name = os.path.basename(folder.rstrip(os.sep)) if folder else ""
    head, _, key = name.rpartition("-")
    if not (head and len(key) == 12 and all(c in "0123456789abcdef" for c in key)):
        return name
    sets, _, preset = head.rpartition("-")
    if preset in PRESET_TITLES and "-to-" in sets:
        return f"{sets.replace('-to-', ' to ', 1)}, {PRESET_TITLES[preset]}"
    return head.replace("-to-", " to ", 1)



def clean_name(text):
    """text as a short file name part: letters, digits, '_', '.', '-' (at most 40)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")[:40] or "set"
