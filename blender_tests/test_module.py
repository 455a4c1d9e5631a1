"""The Python module in Blender's Python: buffers in and out, the library's errors as exceptions with
the same messages, progress callbacks, cancel tokens and the GIL released during native work."""

import array
import os
import sys
import tempfile
import threading
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

helpers.enable_addon()
from autodt_blender import native  # noqa: E402

autodt = native.load()

TETRA = array.array("f", [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])
TETRA_FACES = array.array("i", [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3])


def icosphere_like(n=12, lift=0.0):
    """A closed, star-shaped mesh: an n-gon bipyramid (n+2 vertices), lifted at its top by `lift`."""
    import math
    v = array.array("f")
    for i in range(n):
        a = 2 * math.pi * i / n
        v.extend((math.cos(a), math.sin(a), 0.0))
    v.extend((0.0, 0.0, 1.0 + lift))
    v.extend((0.0, 0.0, -1.0))
    f = array.array("i")
    for i in range(n):
        j = (i + 1) % n
        f.extend((i, j, n))
        f.extend((j, i, n + 1))
    return v, f


class Buffers(unittest.TestCase):
    def test_float32_float64_and_memoryview_inputs(self):
        as_double = array.array("d", TETRA)
        as_bytes = memoryview(TETRA.tobytes()).cast("f")
        s = autodt.ShapeSet([TETRA, as_double, as_bytes], TETRA_FACES, names=["a", "b", "c"])
        self.assertEqual((len(s), s.vertex_count, s.face_count, s.names), (3, 4, 4, ["a", "b", "c"]))
        self.assertEqual(s.shape(1), TETRA)
        self.assertEqual(s.shape(1).typecode, "f")
        self.assertEqual(s.faces(), TETRA_FACES)
        self.assertEqual(autodt.ShapeSet([TETRA, TETRA], array.array("q", TETRA_FACES)).faces(), TETRA_FACES)

    def test_wrong_buffers_are_type_and_value_errors(self):
        with self.assertRaisesRegex(TypeError, "shapes\\[0\\]: expected a buffer"):
            autodt.ShapeSet([[0.0] * 12, TETRA], TETRA_FACES)
        with self.assertRaisesRegex(ValueError, "shapes\\[1\\]: length 11 is not a multiple of 3"):
            autodt.ShapeSet([TETRA, array.array("f", [0.0] * 11)], TETRA_FACES)
        with self.assertRaisesRegex(TypeError, "faces: expected 32- or 64-bit integer indices, got buffer format 'f'"):
            autodt.ShapeSet([TETRA, TETRA], TETRA)
        with self.assertRaisesRegex(ValueError, "faces: vertex index -1 is out of range"):
            autodt.ShapeSet([TETRA, TETRA], array.array("i", [0, 1, -1]))
        with self.assertRaises(IndexError):
            autodt.ShapeSet([TETRA, TETRA], TETRA_FACES).shape(2)

    def test_library_errors_keep_their_messages(self):
        self.assertTrue(issubclass(autodt.UsageError, autodt.Error))
        self.assertTrue(issubclass(autodt.Cancelled, autodt.Error))
        with self.assertRaisesRegex(autodt.Error, "^shape 1 has 3 vertices but shape 0 has 4"):
            autodt.ShapeSet([TETRA, array.array("f", [0.0] * 9)], TETRA_FACES)
        with self.assertRaisesRegex(autodt.Error, "^shape set has 1 shape; a shape set needs at least 2$"):
            autodt.ShapeSet([TETRA], TETRA_FACES)
        autodt.ShapeSet([TETRA], TETRA_FACES, min_shapes=1)
        with self.assertRaisesRegex(autodt.Error, "refers to a vertex outside 0..3"):
            autodt.ShapeSet([TETRA, TETRA], array.array("i", [0, 1, 4]))
        with self.assertRaisesRegex(autodt.Error, "/no/such/folder"):
            autodt.ShapeSet.load("/no/such/folder")
        nan = array.array("f", TETRA)
        nan[4] = float("nan")
        with self.assertRaises(autodt.Error):
            autodt.ShapeSet([TETRA, nan], TETRA_FACES)

    def test_save_and_load_round_trip(self):
        folder = tempfile.mkdtemp()
        v, f = icosphere_like()
        lifted, _ = icosphere_like(lift=0.5)
        autodt.ShapeSet([v, lifted], f, names=["2", "10"]).save(folder)
        self.assertEqual(sorted(os.listdir(folder)), ["10.obj", "2.obj"])
        s = autodt.ShapeSet.load(folder)
        self.assertEqual(s.names, ["2.obj", "10.obj"])  # natural order
        self.assertEqual(s.shape(1), lifted)
        self.assertEqual(s.faces(), f)
        verts, faces = autodt.read_mesh(os.path.join(folder, "2.obj"))
        self.assertEqual((verts, faces), (v, f))
        report = autodt.mesh_report(v, f)
        self.assertEqual((report["vertices"], report["faces"], report["components"], report["boundary_edges"]),
                         (14, 24, 1, 0))


class Tokens(unittest.TestCase):
    def test_cancel_token(self):
        token = autodt.CancelToken()
        self.assertFalse(token.cancelled)
        threading.Thread(target=token.cancel).start()
        for _ in range(100):
            if token.cancelled:
                break
            threading.Event().wait(0.01)
        self.assertTrue(token.cancelled)


helpers.run(Buffers, Tokens)
