"""Training and transfer through the Python module, in Blender's Python outside Blender (as the worker
runs them): options as dicts, progress, cancellation from the callback, model info, transfer, and the
library's errors."""

import array
import math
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
QUICK = {"preset": "tiny", "seed": 1, "threads": 1, "vae.iterations": 20, "simnet.iterations": 10,
         "simnet.iterations2": 5, "gan.iterations": 5}


def tube(rings, segments, bend, radius=0.3, length=2.0):
    """A closed tube along z bent by `bend` radians over its length (rings x segments + 2 caps)."""
    v = array.array("f")
    for r in range(rings):
        t = r / (rings - 1)
        a = bend * t
        cx, cz = (length * (1 - math.cos(a)) / bend, length * math.sin(a) / bend) if bend else (0.0, length * t)
        for s in range(segments):
            p = 2 * math.pi * s / segments
            ox, oy = radius * math.cos(p), radius * math.sin(p)
            v.extend((cx + ox * math.cos(a), oy, cz - ox * math.sin(a)))
    v.extend((0.0, 0.0, 0.0))
    end = (length * (1 - math.cos(bend)) / bend, length * math.sin(bend) / bend) if bend else (0.0, length)
    v.extend((end[0], 0.0, end[1]))
    f = array.array("i")
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            f.extend((a, b, b + segments, a, b + segments, a + segments))
    start, last = rings * segments, (rings - 1) * segments
    for s in range(segments):
        f.extend((start, (s + 1) % segments, s, start + 1, last + s, last + (s + 1) % segments))
    return v, f


def shape_set(rings, segments, n):
    faces = tube(rings, segments, 0.0)[1]
    return autodt.ShapeSet([tube(rings, segments, 0.1 + 1.2 * i / n)[0] for i in range(n)], faces)


SOURCE, TARGET = shape_set(8, 8, 6), shape_set(6, 10, 6)


class Training(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = tempfile.mkdtemp()
        cls.events = []
        cls.result = autodt.train(SOURCE, TARGET, cls.model, QUICK, progress=cls.events.append)

    def test_options(self):
        tiny = autodt.preset_options("tiny")
        self.assertEqual(tiny["preset"], "tiny")
        keys = {p["key"] for p in autodt.parameters()}
        self.assertEqual(keys, set(tiny) - {"preset", "seed", "threads", "rest_source", "rest_target",
                                            "semantic_pairs"})
        with self.assertRaisesRegex(autodt.UsageError, "unknown preset 'huge'"):
            autodt.preset_options("huge")

    def test_options_resolve_once_typed_and_checked(self):
        resolved = autodt.resolve_options({"preset": "tiny", "gan.iterations": 7, "simnet.hubness": "auto",
                                           "gan.residual": True, "seed": 3})
        self.assertEqual(resolved["gan.iterations"], 7)
        self.assertIsInstance(resolved["latent"], int)
        self.assertEqual(resolved["simnet.hubness"], "auto")
        self.assertIs(resolved["gan.residual"], True)
        self.assertEqual(autodt.resolve_options(resolved), resolved)  # resolving twice changes nothing
        for bad, text in [({"latent": 0}, r"'latent' must be an integer in \[1, 4096\], got 0"),
                          ({"latent": 2.5}, "'latent' must be an integer"),
                          ({"gan.batch": 0}, "gan.batch"), ({"simnet.validation": 1.5}, "simnet.validation"),
                          ({"nokey": 1}, "unknown hyperparameter 'nokey'"), ({"latent": None}, "latent"),
                          ({"threads": -1}, "threads"), ({"seed": "x"}, "seed"), ({"preset": 3}, "preset")]:
            with self.subTest(bad=bad), self.assertRaisesRegex(autodt.UsageError, text):
                autodt.resolve_options(bad)
        with self.assertRaisesRegex(autodt.UsageError, "options: expected a dict"):
            autodt.train(SOURCE, TARGET, tempfile.mkdtemp(), ["tiny"])

    def test_trained_every_stage_with_progress(self):
        every = ["vae_source", "vae_target", "simnet", "cyclegan", "choice"]
        self.assertEqual(self.result["stages_run"], every)
        stages = {e["stage"] for e in self.events}
        self.assertTrue(set(every) <= stages, stages)
        info = autodt.read_model_info(self.model)
        self.assertEqual((info["source_vertices"], info["target_vertices"]), (66, 62))
        self.assertEqual((info["source_parts"], info["target_parts"], info["target_rigid_parts"]), (1, 1, 0))
        self.assertEqual(info["finished_stages"], every)
        # The choice: 2 of the 8 source shapes held out with their partners, each candidate's error and
        # agreement on them; the blend refines direct and is chosen only in its place.
        self.assertEqual(info["validation_pairs"], 2)
        errors = info["candidate_errors"]
        self.assertEqual(set(errors), {"vcgan", "direct", "retrieval", "blend"})
        self.assertEqual(set(info["candidate_agreement"]), set(errors))
        if info["choice_refines"]:
            self.assertEqual((info["transfer_method"], info["choice_refines"]), ("blend", "direct"))
            self.assertLess(errors["blend"], errors["direct"])
        else:
            self.assertIn(info["transfer_method"], ("vcgan", "direct", "retrieval"))
        self.assertIn("choice_refines", self.result)
        self.assertEqual(self.result["transfer_method"], info["transfer_method"])
        self.assertEqual(self.result["candidate_errors"], errors)

    def test_transfer(self):
        model = autodt.TransferModel.load(self.model)
        self.assertEqual(model.info["target_vertices"], 62)
        frames = [SOURCE.shape(i) for i in range(3)]
        out = model.transfer(frames)
        self.assertEqual([len(x) for x in out], [62 * 3] * 3)
        self.assertEqual(out[0].typecode, "f")
        self.assertEqual(model.transfer(frames), out)  # deterministic
        self.assertEqual(len(model.target_faces()), TARGET.face_count * 3)
        with self.assertRaisesRegex(autodt.Error, "vertices|vertex"):
            model.transfer([TARGET.shape(0)])
        # Both ways of transferring, and a method that is neither, refused as a usage error.
        for method in ("vcgan", "direct", "retrieval", "examples", "blend"):
            self.assertEqual([len(x) for x in model.transfer(frames, method=method)], [62 * 3] * 3)
        self.assertIn(model.info["transfer_method"], ("vcgan", "direct", "retrieval", "blend"))
        # Progress after each piece of 16 frames; an exception it raises stops the transfer.
        events = []
        model.transfer(frames * 7, progress=events.append)
        self.assertEqual([(e["stage"], e["iteration"], e["total"]) for e in events],
                         [("transfer", 16, 21), ("transfer", 21, 21)])

        def stop(event):
            raise KeyboardInterrupt

        with self.assertRaises(KeyboardInterrupt):
            model.transfer(frames * 7, progress=stop)
        with self.assertRaisesRegex(autodt.UsageError, "progress: expected a callable"):
            model.transfer(frames, progress=3)
        with self.assertRaisesRegex(autodt.UsageError, "method"):
            model.transfer(frames, method="best")

    def test_unknown_hyperparameter_is_the_library_error(self):
        with self.assertRaisesRegex(autodt.Error, "vae.nope"):
            autodt.train(SOURCE, TARGET, tempfile.mkdtemp(), dict(QUICK, **{"vae.nope": 1}))

    def test_a_second_training_at_once_is_refused_in_one_line(self):
        # Trainings of one process share torch's global random generator and thread count (issue 25): a
        # train from another thread, or from another's progress callback, is refused naming the one that
        # runs (they gave models that differed from each other and from one trained alone), and the
        # first gives the model it gives alone.
        outer, refused = tempfile.mkdtemp(), {}

        def attempt(how):
            try:
                autodt.train(SOURCE, TARGET, tempfile.mkdtemp(), QUICK)
                refused[how] = "trained"
            except autodt.Error as error:
                refused[how] = str(error)

        def progress(event):
            if refused:
                return
            attempt("nested")
            thread = threading.Thread(target=attempt, args=("thread",))
            thread.start()
            thread.join()

        result = autodt.train(SOURCE, TARGET, outer, QUICK, progress=progress)
        self.assertIn(f"from within the training into {outer} (a train called from its progress callback)",
                      refused["nested"])
        self.assertIn(f"this process trains into {outer} since", refused["thread"])

        def learned(r):
            return {k: v for k, v in r["final_losses"].items() if "seconds" not in k}
        self.assertEqual(learned(result), learned(self.result))

    def test_an_exception_in_progress_cancels_and_keeps_finished_stages(self):
        folder = tempfile.mkdtemp()

        def progress(event):
            if event["stage"] == "vae_target":
                raise KeyboardInterrupt

        token = autodt.CancelToken()
        with self.assertRaises(KeyboardInterrupt):
            autodt.train(SOURCE, TARGET, folder, QUICK, progress=progress, cancel=token)
        self.assertTrue(token.cancelled)
        self.assertEqual(autodt.read_model_info(folder)["finished_stages"], ["vae_source"])
        with self.assertRaises(autodt.Error):
            autodt.TransferModel.load(folder)
        # Resuming runs only the stages left.
        result = autodt.train(SOURCE, TARGET, folder, QUICK, resume=True)
        self.assertEqual(result["stages_run"], ["vae_target", "simnet", "cyclegan", "choice"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
