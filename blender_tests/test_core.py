"""The add-on's core (no bpy, no native module): npy files, set checks, triangulation, job status,
model keys, finding the worker's interpreter. Runs in Blender (blender_tests/run.sh) and in a plain
Python: python3 blender_tests/test_core.py."""

import array
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "addon"))

from autodt_blender.core import cache, job, npy, shapes  # noqa: E402


def data(label, n, v=4, faces=(0, 1, 2, 0, 2, 3), offset=0.0):
    return shapes.ShapeData(label, [f"s{i}" for i in range(n)],
                            [array.array("f", [offset + i + k for k in range(3 * v)]) for i in range(n)],
                            array.array("i", faces))


class Npy(unittest.TestCase):
    def test_round_trip_float_and_int(self):
        folder = tempfile.mkdtemp()
        for typecode, values, shape in (("f", [0.5, -1.25, 3.0, 4.0, 5.0, 6.0], (2, 1, 3)), ("i", [0, 1, 2], (1, 3))):
            path = os.path.join(folder, f"a_{typecode}.npy")
            npy.write(path, array.array(typecode, values), shape)
            got, got_shape = npy.read(path)
            self.assertEqual(got_shape, shape)
            self.assertEqual(list(got), values)
            with open(path, "rb") as f:
                head = f.read(128)
            self.assertTrue(head.startswith(b"\x93NUMPY\x01\x00"))
            self.assertEqual((len(head[:10]) + int.from_bytes(head[8:10], "little")) % 64, 0)

    def test_shape_mismatch_and_garbage_are_errors(self):
        folder = tempfile.mkdtemp()
        with self.assertRaises(ValueError):
            npy.write(os.path.join(folder, "x.npy"), array.array("f", [1.0]), (2, 3))
        bad = os.path.join(folder, "bad.npy")
        with open(bad, "wb") as f:
            f.write(b"not numpy")
        with self.assertRaisesRegex(ValueError, "not an .npy file"):
            npy.read(bad)


class SetChecks(unittest.TestCase):
    def test_triangulate_fans_polygons(self):
        self.assertEqual(list(shapes.triangulate([(0, 1, 2, 3), (3, 2, 4)])), [0, 1, 2, 0, 2, 3, 3, 2, 4])

    def test_members_with_other_vertex_count_are_named(self):
        members = [("Horse", 10, None), ("Horse.001", 10, None), ("Camel", 12, None)]
        with self.assertRaisesRegex(shapes.InputError, "'Camel' has 12 vertices but 'Horse' has 10"):
            shapes.check_members("source set", members)

    def test_members_with_other_faces_are_named(self):
        members = [("A", 4, ((0, 1, 2),)), ("B", 4, ((0, 2, 1),))]
        with self.assertRaisesRegex(shapes.InputError, "'B' has the same vertex count as 'A' but other faces"):
            shapes.check_members("target set", members)

    def test_empty_and_single_sets(self):
        with self.assertRaisesRegex(shapes.InputError, "source set is empty"):
            shapes.check_set(data("source set", 0))
        with self.assertRaisesRegex(shapes.InputError, "has only 1 shape \\('s0'\\)"):
            shapes.check_set(data("source set", 1))
        shapes.check_set(data("animation", 1), min_shapes=1)
        shapes.check_set(data("source set", 2))

    def test_model_for_other_meshes(self):
        info = {"source_vertices": 5, "target_vertices": 7}
        with self.assertRaisesRegex(shapes.InputError, "trained for other meshes: its source has 5 vertices"):
            shapes.check_against_model(info, source=data("animation", 2))
        with self.assertRaisesRegex(shapes.InputError, "its target has 7 vertices but 'Bar' has 8"):
            shapes.check_against_model(info, target_vertices=8, target_name="Bar")
        shapes.check_against_model({"source_vertices": 4, "target_vertices": 8}, source=data("a", 2),
                                   target_vertices=8, target_name="Bar")


class JobFiles(unittest.TestCase):
    def test_job_folder_round_trip(self):
        folder = tempfile.mkdtemp()
        src, tgt = data("source set", 3), data("target set", 2, v=5, faces=(0, 1, 2, 2, 3, 4))
        job.write_job(folder, src, tgt, os.path.join(folder, "model"), {"preset": "tiny", "seed": 3})
        spec, src2, tgt2 = job.read_job(folder)
        self.assertEqual(spec["options"], {"preset": "tiny", "seed": 3})
        self.assertEqual(spec["model_dir"], os.path.join(folder, "model"))
        for a, b in ((src, src2), (tgt, tgt2)):
            self.assertEqual(a.names, b.names)
            self.assertEqual([list(s) for s in a.shapes], [list(s) for s in b.shapes])
            self.assertEqual(list(a.faces), list(b.faces))

    def test_status_follows_events(self):
        s = job.JobStatus()
        s.apply({"event": "progress", "stage": "vae_source", "iteration": 25, "total": 100,
                 "losses": {"reconstruction": 0.5}, "elapsed_s": 3.0, "eta_s": 75.0, "message": ""})
        self.assertAlmostEqual(s.fraction, 0.25)
        self.assertEqual(s.summary(), "Source VAE: 25/100, 1 min 15 s left")
        self.assertEqual(s.losses_text(), "reconstruction 0.5")
        s.apply({"event": "error", "message": "boom"})
        self.assertEqual((s.state, s.error), ("failed", "boom"))

    def test_a_crashing_worker_fails_the_job_with_its_log(self):
        folder = tempfile.mkdtemp()
        job.write_job(folder, data("source set", 2), data("target set", 2), os.path.join(folder, "m"), {})
        script = "import sys; print('{\"event\": \"log\", \"message\": \"hello\"}', flush=True); " \
                 "sys.stderr.write('Segmentation fault\\n'); sys.exit(139)"
        status = job.TrainJob(folder, [sys.executable, "-c", script]).wait(timeout=30)
        self.assertEqual(status.state, "failed")
        self.assertIn("ended unexpectedly (exit status 139)", status.error)
        self.assertIn("Segmentation fault", status.error)
        self.assertEqual(status.messages, ["hello"])

    def test_cancel_stops_a_worker_that_ignores_sigterm(self):
        folder = tempfile.mkdtemp()
        job.write_job(folder, data("source set", 2), data("target set", 2), os.path.join(folder, "m"), {})
        script = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('{}', flush=True); " \
                 "time.sleep(60)"
        j = job.TrainJob(folder, [sys.executable, "-c", script])
        import time
        time.sleep(0.3)
        started = time.monotonic()
        j.cancel()
        status = j.wait(timeout=10)
        self.assertEqual(status.state, "cancelled")
        self.assertLess(time.monotonic() - started, job.CANCEL_GRACE_S + 1.5)


class ModelKeys(unittest.TestCase):
    def test_key_depends_on_every_input(self):
        src, tgt = data("s", 3), data("t", 2)
        key = cache.model_key(src, tgt, {"preset": "fast", "seed": 0})
        self.assertEqual(key, cache.model_key(data("s", 3), data("t", 2), {"seed": 0, "preset": "fast"}))
        self.assertNotEqual(key, cache.model_key(src, tgt, {"preset": "fast", "seed": 1}))
        self.assertNotEqual(key, cache.model_key(data("s", 3, offset=0.5), tgt, {"preset": "fast", "seed": 0}))
        self.assertNotEqual(key, cache.model_key(tgt, src, {"preset": "fast", "seed": 0}))
        folder = cache.model_folder("/m", "Tube", "Bar (copy)", key)
        self.assertEqual(folder, f"/m/Tube-to-Bar_copy-{key[:12]}")


class Interpreter(unittest.TestCase):
    def test_finds_a_python_of_this_version(self):
        python = job.find_python()
        self.assertIsNotNone(python)
        out = __import__("subprocess").run([python, "-c", "import sys; print(*sys.version_info[:2])"],
                                           capture_output=True, text=True).stdout.split()
        self.assertEqual(tuple(int(x) for x in out), tuple(sys.version_info[:2]))
        self.assertIsNone(job.find_python(version=(2, 1), candidates=[python]))


if __name__ == "__main__":
    if "bpy" in sys.modules:
        sys.path.insert(0, HERE)
        import helpers
        helpers.run(Npy, SetChecks, JobFiles, ModelKeys, Interpreter)
    else:
        unittest.main()
