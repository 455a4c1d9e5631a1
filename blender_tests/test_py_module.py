"""The Python module (as the add-on vendors it) in a Python of Blender's version outside Blender, as
the training worker uses it: buffers in and out, the library's errors as exceptions with the same
messages, progress callbacks, cancel tokens and the GIL released during native work.

Outside Blender because offscreen rendering (LFD) inside Blender's process draws nothing: Blender's
libGL takes the OSMesa renderer's GL calls (a known issue; training never runs inside Blender)."""

import array
import os
import sys
import tempfile
import threading
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.environ.get("AUTODT_BUILD_DIR", os.path.join(os.path.dirname(HERE), "build"))
sys.path.insert(0, os.path.join(BUILD, "addon"))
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

    def test_wrong_buffers_are_usage_errors(self):
        with self.assertRaisesRegex(autodt.UsageError, "shapes\\[0\\]: expected a buffer"):
            autodt.ShapeSet([[0.0] * 12, TETRA], TETRA_FACES)
        with self.assertRaisesRegex(autodt.UsageError, "shapes\\[1\\]: length 11 is not a multiple of 3"):
            autodt.ShapeSet([TETRA, array.array("f", [0.0] * 11)], TETRA_FACES)
        with self.assertRaisesRegex(autodt.UsageError, "faces: expected 32- or 64-bit integer indices, got buffer format 'f'"):
            autodt.ShapeSet([TETRA, TETRA], TETRA)
        with self.assertRaisesRegex(autodt.UsageError, "faces: vertex index -1 is out of range"):
            autodt.ShapeSet([TETRA, TETRA], array.array("i", [0, 1, -1]))
        with self.assertRaisesRegex(autodt.UsageError, "index: 2 is outside 0..1"):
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


class HostileArguments(unittest.TestCase):
    """Every wrong argument is an autodt.Error (UsageError) with a message naming it: never a bare
    TypeError / ValueError / RuntimeError, and never a crash (issue 13)."""

    def test_none_and_wrong_types(self):
        s = autodt.ShapeSet([TETRA, TETRA], TETRA_FACES)
        cases = [
            (lambda: autodt.ShapeSet(None, TETRA_FACES), "shapes: expected a list of vertex buffers, got NoneType"),
            (lambda: autodt.ShapeSet([TETRA, TETRA], None), "faces: expected a buffer"),
            (lambda: autodt.ShapeSet([TETRA, TETRA], TETRA_FACES, names=[1, 2]), "names\\[0\\]: expected a str"),
            (lambda: autodt.ShapeSet.load(None), "path: expected a path"),
            (lambda: autodt.read_mesh(3), "path: expected a path"),
            (lambda: autodt.mesh_report(TETRA, "faces"), "faces: expected a buffer"),
            (lambda: autodt.mesh_report(array.array("b", [1, 2, 3]), TETRA_FACES), "vertices: expected float32"),
            (lambda: s.shape("0"), "index: expected an integer, got str"),
            (lambda: s.save(None), "folder: expected a path"),
            (lambda: autodt.lfd_descriptors(None), "set: expected an autodt.ShapeSet, got NoneType"),
            (lambda: autodt.lfd_descriptors(s, threads=10000), "threads: 10000 is outside 0..256"),
            (lambda: autodt.lfd_descriptors(s, progress=3), "progress: expected a callable"),
            (lambda: autodt.lfd_descriptors(s, cancel="no"), "cancel: expected an autodt.CancelToken or None"),
            (lambda: autodt.lfd_distance(None, b""), "a: expected an LFD descriptor"),
            (lambda: autodt.lfd_distance_matrix(b"x", []), "a: expected a list of LFD descriptors"),
            (lambda: autodt.train(None, s, "m"), "source: expected an autodt.ShapeSet, got NoneType"),
            (lambda: autodt.train(s, s, None), "model_dir: expected a path"),
            (lambda: autodt.train(s, s, "m", options=[1]), "options: expected a dict or None"),
            (lambda: autodt.train(s, s, "m", options={"seed": "x"}), "the option 'seed' must be an integer"),
            (lambda: autodt.train(s, s, "m", options={"seed": -1}), "the option 'seed' must be between 0"),
            (lambda: autodt.train(s, s, "m", options={"threads": 10000}), "the option 'threads' must be between 0 and 256"),
            (lambda: autodt.train(s, s, "m", options={"latent": "big"}), "latent"),
            (lambda: autodt.train(s, s, "m", options={"latent": None}), "latent"),
            (lambda: autodt.train(s, s, "m", options={"preset": 1}), "the option 'preset' must be a name"),
            (lambda: autodt.train(s, s, "m", options={"rest_source": 5}), "rest shape index 5"),
            (lambda: autodt.resolve_options(3), "options: expected a dict or None, got int"),
            # The configuration's ranges (autodt/vcgan/config.h), as the CLI's --set checks them.
            (lambda: autodt.resolve_options({"latent": 0}), "latent"),
            (lambda: autodt.resolve_options({"latent": 2.5}), "latent"),
            (lambda: autodt.resolve_options({"gan.batch": 0}), "gan.batch"),
            (lambda: autodt.resolve_options({"vae.iterations": -5}), "vae.iterations"),
            (lambda: autodt.resolve_options({"simnet.validation": 1.5}), "simnet.validation"),
            # Typed alike (issue 25): seed=True was taken as 1 and latent="32" as 32, seed="1" refused.
            (lambda: autodt.resolve_options({"seed": True}), "the option 'seed' must be an integer, got True"),
            (lambda: autodt.resolve_options({"latent": "32"}), "'latent' must be an integer in \\[1, 4096\\], got '32'"),
            (lambda: autodt.resolve_options({"latent": True}), "'latent' must be an integer"),
            (lambda: autodt.train(s, s, "m", resume=1), "resume: expected True or False"),
            (lambda: autodt.TransferModel.load(None), "model_dir: expected a path"),
            (lambda: autodt.read_model_info(b"x"), "model_dir: expected a path"),
            (lambda: autodt.preset_options(None), "preset: expected a str"),
        ]
        for call, message in cases:
            with self.subTest(message=message):
                with self.assertRaisesRegex(autodt.UsageError, message):
                    call()

    def test_mesh_report_with_an_index_beyond_the_vertices_is_an_error_not_a_crash(self):
        with self.assertRaisesRegex(autodt.Error, "refers to vertex 4, outside 0..3"):
            autodt.mesh_report(TETRA, array.array("i", [0, 1, 4]))
        with self.assertRaisesRegex(autodt.Error, "refers to vertex 1000000"):
            autodt.mesh_report(TETRA, array.array("i", [0, 1, 1000000]))

    def test_saving_names_that_are_not_plain_file_names_writes_nothing(self):
        with tempfile.TemporaryDirectory() as tmp:
            for names in (["../x", "y"], ["/abs", "y"], ["a/b", "y"]):
                s = autodt.ShapeSet([TETRA, TETRA], TETRA_FACES, names=names)
                with self.assertRaisesRegex(autodt.UsageError, "is not a plain file name"):
                    s.save(os.path.join(tmp, "out"))
            self.assertEqual(os.listdir(tmp), [])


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


def small_set(n=4):
    v, f = icosphere_like(16)
    shapes = [icosphere_like(16, lift=1.5 * i)[0] for i in range(n)]
    return autodt.ShapeSet(shapes, f)


class Lfd(unittest.TestCase):
    def test_descriptors_distances_and_progress(self):
        s = small_set(3)
        events = []
        d = autodt.lfd_descriptors(s, threads=1, progress=events.append)
        self.assertEqual([len(x) for x in d], [autodt.LFD_DESCRIPTOR_BYTES] * 3)
        self.assertTrue(all(isinstance(x, bytes) for x in d))
        self.assertTrue(events)
        self.assertEqual(events[-1]["stage"], "lfd")
        self.assertEqual(set(events[-1]), {"stage", "iteration", "total", "losses", "elapsed_s", "eta_s", "message"})
        self.assertEqual(autodt.lfd_distance(d[0], d[0]), 0)
        self.assertGreater(autodt.lfd_distance(d[0], d[2]), 0)
        m = autodt.lfd_distance_matrix(d, d, threads=1)
        self.assertEqual([m[i][i] for i in range(3)], [0, 0, 0])
        self.assertEqual(m[0][2], m[2][0])
        with self.assertRaisesRegex(autodt.UsageError, "b: an LFD descriptor has 4700 bytes, got 3"):
            autodt.lfd_distance(d[0], b"abc")

    def test_an_exception_in_the_callback_cancels_and_propagates(self):
        calls = []

        def progress(event):
            calls.append(event)
            raise KeyError("stop here")

        token = autodt.CancelToken()
        with self.assertRaisesRegex(KeyError, "stop here"):
            autodt.lfd_descriptors(small_set(6), threads=1, progress=progress, cancel=token)
        self.assertEqual(len(calls), 1)
        self.assertTrue(token.cancelled)

    def test_a_cancelled_token_raises_cancelled(self):
        token = autodt.CancelToken()
        token.cancel()
        with self.assertRaises(autodt.Cancelled):
            autodt.lfd_descriptors(small_set(3), threads=1, cancel=token)

    def test_the_gil_is_released_while_native_code_runs(self):
        ticks = []
        stop = threading.Event()

        def ticker():
            while not stop.is_set():
                ticks.append(1)
                stop.wait(0.001)

        s = small_set(3)
        thread = threading.Thread(target=ticker)
        thread.start()
        try:
            autodt.lfd_descriptors(s, threads=1)
        finally:
            stop.set()
            thread.join()
        # Without the release, the ticker would not run at all during the native call.
        self.assertGreater(len(ticks), 5)


if __name__ == "__main__":
    unittest.main(verbosity=2)
