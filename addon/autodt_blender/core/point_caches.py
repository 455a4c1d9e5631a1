"""Point cache files (.pc2) the add-on wrote, kept in step with the Mesh Cache modifiers that play
them, through undo and redo as well (which bring modifiers back or take them away but know nothing of
files): a file no modifier plays any more is moved into a folder `removed` beside it, and moved back
when a modifier plays it again. Files there go for good only once no undo step can want them: when
another file is opened and the one left was saved as it was (purge). Needs no bpy: the paths come
from the caller (absolute, normalised)."""

import os

REMOVED_FOLDER = "removed"


def removed_path(path):
    return os.path.join(os.path.dirname(path), REMOVED_FOLDER, os.path.basename(path))


def reconcile(known, played):
    """Moves back the files in `played` (played by a modifier now) that are only in their removed
    folder, and moves into it the files of `known` (written or played in this session) that are not
    played. Returns the paths moved away."""
    for path in played:
        if not os.path.exists(path) and os.path.exists(removed_path(path)):
            os.replace(removed_path(path), path)
    moved = []
    for path in sorted(set(known) - set(played)):
        if os.path.exists(path):
            os.makedirs(os.path.dirname(removed_path(path)), exist_ok=True)
            os.replace(path, removed_path(path))
            moved.append(path)
    return moved


def purge(known, played):
    """Deletes the removed copies of the files of `known` that are not in `played`."""
    for path in set(known) - set(played):
        if os.path.exists(removed_path(path)):
            os.remove(removed_path(path))
