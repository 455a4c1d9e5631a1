"""Shape data gathered from a scene, and the checks that turn bad input into one clear message.

A ShapeData is what the native module's ShapeSet is made from: names, one array('f') of #V*3
coordinates per shape, and one array('i') of #F*3 triangle indices shared by all.
"""

import array
import hashlib

#: Shape keys whose name starts with this were written by autodt (transfer results); they are never
#: read back as part of a shape set.
RESULT_KEY_PREFIX = "autodt "


class InputError(Exception):
    """Bad input found before anything runs; the message is shown to the user as it is."""


class ShapeData:
    def __init__(self, label, names, shapes, faces, frames=None, digest=None):
        self.label = label    # what the user chose, for messages ("source set", ...)
        self.names = list(names)
        self.shapes = list(shapes)
        self.faces = faces
        self.frames = list(frames) if frames is not None else None  # frame numbers (animations)
        self._digest = digest  # given when another process computed it

    def digest(self):
        """Hex digest of what the set holds (shape count, vertex count, faces, every coordinate): equal
        digests, equal sets. Computed once; the frame reader computes it in its own process, so that
        an animated set is keyed without hashing its frames on Blender's main thread."""
        if self._digest is None:
            h = hashlib.sha256(f"{len(self.shapes)} {self.vertex_count}\n".encode())
            h.update(self.faces.tobytes())
            for shape in self.shapes:
                h.update(shape.tobytes())
            self._digest = h.hexdigest()
        return self._digest

    def __len__(self):
        return len(self.shapes)

    @property
    def vertex_count(self):
        return len(self.shapes[0]) // 3 if self.shapes else 0

    def signature(self):
        """(vertex count, face count) identifying the mesh a model was trained for."""
        return self.vertex_count, len(self.faces) // 3


def triangulate(polygons):
    """Fan-triangulates polygons (sequences of vertex indices) as (c0, ci, ci+1), the rule autodt's
    mesh reader uses, so a quad mesh gives the same triangles in Blender and from an OBJ file.
    Returns array('i') of #F*3 indices."""
    faces = array.array("i")
    for poly in polygons:
        for i in range(1, len(poly) - 1):
            faces.extend((poly[0], poly[i], poly[i + 1]))
    return faces


def check_members(label, members):
    """Checks that the members of a set (name, vertex count, polygon tuple or None) share one topology;
    raises InputError naming the first that differs from the first member."""
    if not members:
        raise InputError(f"{label} is empty: it needs at least 2 shapes")
    first_name, first_count, first_polys = members[0]
    for name, count, polys in members[1:]:
        if count != first_count:
            raise InputError(f"{label}: '{name}' has {count} vertices but '{first_name}' has {first_count}; "
                             f"every shape of a set needs the same mesh")
        if first_polys is not None and polys is not None and polys != first_polys:
            raise InputError(f"{label}: '{name}' has the same vertex count as '{first_name}' but other faces; "
                             f"every shape of a set needs the same mesh")


def check_set(data, min_shapes=2):
    """Raises InputError for an empty set, a set of fewer than min_shapes shapes, or a set without faces."""
    if len(data) == 0:
        raise InputError(f"{data.label} is empty: it needs at least {min_shapes} shapes")
    if len(data) < min_shapes:
        raise InputError(f"{data.label} has only 1 shape ('{data.names[0]}'); a set needs at least {min_shapes} "
                         f"to learn deformations from")
    if data.vertex_count == 0 or len(data.faces) == 0:
        raise InputError(f"{data.label}: '{data.names[0]}' has no faces")


def check_against_model(info, source=None, target_vertices=None, target_name=None):
    """Raises InputError when the animation (`source`, a ShapeData) or the target object's vertex count
    does not match the meshes the model was trained for (`info`: TransferModel.info)."""
    if source is not None and source.vertex_count != info["source_vertices"]:
        raise InputError(f"the model was trained for other meshes: its source has {info['source_vertices']} "
                         f"vertices but the {source.label} ('{source.names[0]}') has {source.vertex_count}")
    if target_vertices is not None and target_vertices != info["target_vertices"]:
        raise InputError(f"the model was trained for other meshes: its target has {info['target_vertices']} "
                         f"vertices but '{target_name}' has {target_vertices}")


def parse_overrides(text):
    """{key: value} of "KEY=VALUE KEY=VALUE" (spaces or commas between): a value that reads as a number
    is a float, true / false a bool, any other (such as "auto") stays text; InputError on bad syntax.
    Whether a key exists and its value is allowed is for the configuration to say
    (autodt.resolve_options, which takes text only for "auto")."""
    out = {}
    for item in text.replace(",", " ").split():
        key, eq, value = item.partition("=")
        if not eq or not key or not value:
            raise InputError(f"hyperparameters: expected KEY=VALUE, got '{item}'")
        if value in ("true", "false"):
            out[key] = value == "true"
            continue
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out
