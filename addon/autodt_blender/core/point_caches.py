"""Point cache files (.pc2) the add-on wrote, kept in step with the Mesh Cache modifiers that play
them, through undo and redo as well (which bring modifiers back or take them away but know nothing of
files): a file no modifier plays any more is moved into a folder `removed` beside it, and moved back
when a modifier plays it again. Files there go for good only once no undo step can want them: when
another file is opened and the one left was saved as it was (purge). Needs no bpy: the paths come
from the caller (absolute, normalised)."""

import array
import hashlib
import os
import struct
import sys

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


def write_pc2(path, results):
    """Writes results (array('f') of #V*3 each, one per sample) as a PC2 point cache (Blender's Mesh
    Cache format: a 32-byte header, then float32 x y z per point per sample), staged and renamed. The
    header's start is 0 and its sampling 1: the Mesh Cache modifier maps scene frames to samples."""
    count = len(results[0]) // 3
    header = struct.pack("<12siiffi", b"POINTCACHE2\0", 1, count, 0.0, 1.0, len(results))
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "wb") as f:
            f.write(header)
            for coords in results:
                f.write(coords.tobytes() if sys.byteorder == "little" else _swapped(coords).tobytes())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _swapped(values):
    out = array.array(values.typecode, values)
    out.byteswap()
    return out


def content_digest(results):
    """A short digest of the results (array('f') each), for the name of their point cache file: undo
    can bring back a modifier that plays an earlier result, whose file must still be that result's."""
    return hashlib.sha256(b"".join(r.tobytes() for r in results)).hexdigest()[:10]
