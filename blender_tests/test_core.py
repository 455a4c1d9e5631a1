"""The add-on's core (no bpy, no native module): npy files, set checks, triangulation, job folders,
the worker process (status, crash, cancel, kill, the job folder removed), progress text, model keys,
finding the worker's interpreter. Runs in Blender (blender_tests/run.sh) and in a plain
Python: python3 blender_tests/test_core.py."""

import array
import os
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "addon"))

from autodt_blender import progress_text  # noqa: E402
from autodt_blender.core import (cache, deformers, frame_reading, job_folder, method_choice, next_step, npy,  # noqa: E402
                                 point_caches, pose_check, shapes, slices, timings, worker_process)
from autodt_blender.core.window_progress import WindowProgress  # noqa: E402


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


class Slices(unittest.TestCase):
    def test_advanced_a_slice_at_a_time(self):
        ended = []

        def steps():
            try:
                for _ in range(3):
                    yield
                return "result"
            finally:
                ended.append(True)
        work = slices.Sliced(steps())
        self.assertEqual([work.advance(0), work.advance(0), work.advance(0), work.advance(0)], [False] * 3 + [True])
        self.assertEqual((work.result, ended), ("result", [True]))
        self.assertTrue(slices.Sliced(steps()).advance(10))
        work = slices.Sliced(steps())
        work.advance(0)
        work.close()
        self.assertEqual(ended, [True, True, True])
        self.assertEqual(slices.finish(steps()), "result")

    def test_a_step_can_end_its_slice(self):
        def steps():
            yield
            yield slices.END_SLICE
            yield
            yield
        work = slices.Sliced(steps())
        self.assertEqual([work.advance(10), work.advance(10)], [False, True])

    def test_npy_rows_one_at_a_time(self):
        path = os.path.join(tempfile.mkdtemp(), "rows.npy")
        rows = [array.array("f", [float(i)] * 6) for i in range(3)]
        npy.write(path, array.array("f", [v for row in rows for v in row]), (3, 2, 3))
        shape, each = npy.each_row(path)
        self.assertEqual((shape, list(next(each))), ((3, 2, 3), [0.0] * 6))
        self.assertEqual([list(row) for row in each], [[1.0] * 6, [2.0] * 6])

    def test_npy_read_a_few_rows_per_step(self):
        chunk, npy.CHUNK_BYTES = npy.CHUNK_BYTES, 2400
        self.addCleanup(setattr, npy, "CHUNK_BYTES", chunk)
        path = os.path.join(tempfile.mkdtemp(), "a.npy")
        rows = [array.array("f", [float(i)] * 300) for i in range(4)]
        slices.finish(npy.write_slices(path, rows, "f", (4, 100, 3)))
        reading = slices.Sliced(npy.read_rows_slices(path))
        advances = 1
        while not reading.advance(0):
            advances += 1
        got, shape = reading.result
        self.assertEqual((shape, [list(r) for r in got], advances), ((4, 100, 3), [list(r) for r in rows], 3))
        with open(path, "r+b") as f:
            f.truncate(os.path.getsize(path) - 8)
        with self.assertRaisesRegex(ValueError, "truncated .1198 of 1200 values"):
            slices.finish(npy.read_rows_slices(path))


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
        job_folder.write_job(folder, src, tgt, os.path.join(folder, "model"), {"preset": "tiny", "seed": 3})
        spec, src2, tgt2 = job_folder.read_job(folder)
        self.assertEqual(spec["options"], {"preset": "tiny", "seed": 3})
        self.assertEqual(spec["model_dir"], os.path.join(folder, "model"))
        for a, b in ((src, src2), (tgt, tgt2)):
            self.assertEqual(a.names, b.names)
            self.assertEqual([list(s) for s in a.shapes], [list(s) for s in b.shapes])
            self.assertEqual(list(a.faces), list(b.faces))


def progress(stage, iteration, total, eta, losses=None):
    return {"event": "progress", "stage": stage, "iteration": iteration, "total": total,
            "losses": losses or {}, "elapsed_s": 3.0, "eta_s": eta, "message": ""}


class Progress(unittest.TestCase):
    def test_a_substep_counts_for_the_stage_it_runs_in(self):
        s = worker_process.JobStatus()
        s.apply(progress("prepare", 1, 2, 1.0))
        s.apply(progress("correspondence", 3, 30, 9.0))
        self.assertEqual((s.stage, s.iteration, s.total), ("prepare", 3, 30))
        self.assertEqual(progress_text.stage_line(s), "Stage 1 of 6: Reading shapes")
        for substep in ("pose_distances", "direct_errors", "lfd_distances"):
            s.apply(progress(substep, 4, 40, 9.5))
            self.assertEqual((s.stage, s.iteration, s.total), ("prepare", 4, 40), substep)

    def test_status_follows_events(self):
        s = worker_process.JobStatus()
        s.apply(progress("vae_source", 25, 100, 75.0, {"reconstruction": 0.5}))
        self.assertAlmostEqual(s.fraction, 0.25)
        self.assertEqual(progress_text.stage_line(s), "Stage 2 of 6: Source poses")
        # The later stages have not been timed: the total is a lower bound.
        self.assertEqual(progress_text.summary(s), "Stage 2 of 6: Source poses (25/100), "
                                                   "at least 1 min 15 s left")
        self.assertEqual(progress_text.losses_text(s), "reconstruction 0.5")
        # A note keeps the counts; a new stage starts from none.
        s.apply({"event": "progress", "stage": "vae_source", "iteration": 0, "total": 0, "message": "a note"})
        self.assertEqual((s.iteration, s.total, s.messages[-1]), (25, 100, "a note"))
        s.apply({"event": "progress", "stage": "simnet", "iteration": 0, "total": 0, "message": "next"})
        self.assertEqual((s.iteration, s.total, s.stage), (0, 0, "simnet"))
        s.apply({"event": "error", "message": "boom"})
        self.assertEqual((s.state, s.error), ("failed", "boom"))

    def test_total_time_left_counts_a_later_stage_like_a_finished_one(self):
        s = worker_process.JobStatus()
        s.apply(progress("vae_source", 1, 10, 9.0))
        s.stage_started["vae_source"] -= 40.0  # the source VAE ran 40 s
        s.apply(progress("vae_target", 1, 10, 30.0))
        self.assertAlmostEqual(s.stage_seconds["vae_source"], 40.0, delta=1.0)
        self.assertEqual(s.losses, {})  # the previous stage's losses are not shown under this one
        seconds, exact = progress_text.total_left(s)
        self.assertFalse(exact)  # SimNet and CycleGAN not timed yet
        self.assertAlmostEqual(seconds, 30.0)
        s.apply(progress("lfd", 0, 8, 20.0))
        self.assertEqual(progress_text.stage_number(s.stage), 4)
        s.apply(progress("cyclegan", 5, 10, 12.0))
        self.assertEqual(progress_text.total_left(s), (12.0, True))
        # The choice after it takes seconds: nothing is added for it.
        self.assertEqual(progress_text.status_bar_line(s), "AutoDT training: stage 5 of 6, 50%, 12 s left")

    def test_a_lower_bound_of_seconds_says_estimating(self):
        # At 73% of a stage whose later stages were not timed, "At least 0 s left" said nothing.
        s = worker_process.JobStatus()
        s.apply(progress("vae_source", 73, 100, 2.0))
        self.assertEqual(progress_text.time_left_text(s), "Estimating the time left")
        self.assertEqual(progress_text.status_bar_line(s), "AutoDT training: stage 2 of 6, 73%")
        s.apply(progress("vae_source", 74, 100, 45.0))
        self.assertEqual(progress_text.time_left_text(s), "At least 45 s left")

    def test_losses_and_notes_in_plain_words(self):
        self.assertEqual(progress_text.loss_title("kl"), "Spread of the poses")
        self.assertEqual(progress_text.loss_title("recon"), "Shape error")
        self.assertEqual(progress_text.plain_note("the source set has 12 shapes (< 40): added 28 blends of shapes "
                                                  "with their nearest neighbour in feature space"),
                         "the source set has 12 shapes (< 40): added 28 in-between poses (each shape blended with "
                         "the one most like it)")

    def test_overall_percent_counts_the_finished_stages(self):
        s = worker_process.JobStatus()
        self.assertEqual(progress_text.overall_percent(s), 0)
        s.apply(progress("prepare", 1, 2, 1.0))
        self.assertEqual(progress_text.overall_percent(s), 10)
        s.apply(progress("vae_target", 5, 10, 1.0))
        self.assertEqual(progress_text.overall_percent(s), 50)
        s.apply(progress("cyclegan", 10, 10, 0.0))
        self.assertEqual(progress_text.overall_percent(s), 100)
        s.apply(progress("choice", 1, 4, 0.0))
        self.assertEqual(progress_text.overall_percent(s), 100)

    def test_text_bar_is_full_only_at_the_end(self):
        self.assertEqual(progress_text.bar(0.0, 4), "\u2591" * 4)
        self.assertEqual(progress_text.bar(0.99, 4), "\u2588" * 3 + "\u2591")
        self.assertEqual(progress_text.bar(1.5, 4), "\u2588" * 4)

    def test_a_transfer_counts_the_frames_the_worker_finished_with_its_time_left(self):
        from types import SimpleNamespace
        from autodt_blender.core.worker_process import JobStatus
        status = JobStatus()
        run = SimpleNamespace(total=250, phase="computing", job=SimpleNamespace(status=status))
        status.apply({"event": "progress", "stage": "transferring", "iteration": 0, "total": 250})
        self.assertEqual(progress_text.transfer_lines(run), ("Transferring 250 frames", "Estimating the time left"))
        status.apply({"event": "progress", "stage": "transferring", "iteration": 48, "total": 250, "eta_s": 21.0})
        self.assertEqual(progress_text.transfer_progress(run), ("Transferring frame 48 of 250", 48 / 250, 21.0))
        self.assertEqual(progress_text.transfer_lines(run), ("Frame 48 of 250", "About 21 s left"))
        self.assertEqual(progress_text.transfer_status_line(run), "AutoDT: transferring frame 48 of 250, about 21 s left")

    def test_window_progress_begins_once_updates_on_change_and_ends_once(self):
        calls = []
        p = WindowProgress(lambda low, high: calls.append(("begin", low, high)),
                           lambda value: calls.append(("update", value)), lambda: calls.append(("end",)))
        p.end()  # not shown: nothing to end
        self.assertFalse(p.shown)
        for value in (10, 10, 30, 140):
            p.show(value)
        self.assertEqual((p.shown, p.value), (True, 100))
        p.end()
        p.end()
        self.assertIsNone(p.value)
        p.show(-5)  # another job: begun again
        self.assertEqual(calls, [("begin", 0, 100), ("update", 10), ("update", 30), ("update", 100), ("end",),
                                 ("begin", 0, 100), ("update", 0)])

    def test_durations(self):
        self.assertEqual(progress_text.format_duration(75), "1 min 15 s")
        self.assertEqual(progress_text.format_duration(7300), "2 h 01 min")
        self.assertEqual(progress_text.format_duration(-1), "?")


class MethodChoice(unittest.TestCase):
    def test_the_candidates_in_order_of_error_with_the_chosen_one_marked(self):
        info = {"transfer_method": "vcgan", "validation_pairs": 5,
                "candidate_errors": {"direct": 0.0314, "retrieval": 0.0137, "vcgan": 0.0108}}
        self.assertEqual(method_choice.choice_lines(info),
                         ["Transfer: Networks, the least error", "Error on 5 held-out poses:",
                          "Networks 0.0108  (chosen)", "Nearest example 0.0137", "Direct 0.0314"])

    def test_a_choice_by_the_agreement_alone_shows_its_figures(self):
        info = {"transfer_method": "direct", "validation_pairs": 8, "choice_by_agreement": True,
                "candidate_errors": {"direct": 0.165, "retrieval": 0.132, "vcgan": 0.147},
                "candidate_agreement": {"direct": 0.47, "retrieval": 1.24, "vcgan": 1.28}}
        self.assertEqual(method_choice.choice_lines(info),
                         ["Transfer: Direct, posed most like the source",
                          "Pose likeness on 8 held-out poses:", "Direct 0.47  (chosen)", "Nearest example 1.24",
                          "Networks 1.28"])

    def test_a_refinement_chosen_by_less_error_says_what_it_refines(self):
        info = {"transfer_method": "blend", "validation_pairs": 9, "choice_refines": "direct",
                "candidate_errors": {"blend": 0.0112, "direct": 0.0130, "retrieval": 0.0099, "vcgan": 0.0103},
                "candidate_agreement": {"blend": 0.99, "direct": 0.96, "retrieval": 1.01, "vcgan": 1.01}}
        self.assertEqual(method_choice.choice_lines(info),
                         ["Transfer: Direct + networks: Direct posed most like the source, the networks where it "
                          "misses the examples' motion (less error)", "Error on 9 held-out poses:",
                          "Nearest example 0.0099", "Networks 0.0103", "Direct + networks 0.0112  (chosen)",
                          "Direct 0.0130"])

    def test_a_model_without_the_choice_says_how_its_method_was_decided(self):
        self.assertEqual(method_choice.choice_lines({"transfer_method": "direct", "candidate_errors": {}}),
                         ["Transfer: Direct (its examples fit direct transfer)"])
        self.assertEqual(method_choice.choice_lines({"transfer_method": "vcgan"}),
                         ["Transfer: Networks (the direct fit did not hold)"])


class WorkerProcess(unittest.TestCase):
    def job(self, script, keep_log=None):
        folder = tempfile.mkdtemp(prefix="autodt-job-")
        job_folder.write_job(folder, data("source set", 2), data("target set", 2), os.path.join(folder, "m"), {})
        return worker_process.WorkerJob(folder, [sys.executable, "-c", script], keep_log=keep_log)

    def test_a_crashing_worker_fails_the_job_keeps_its_log_and_removes_the_folder(self):
        keep = os.path.join(tempfile.mkdtemp(), "logs", "m.log")
        script = "import sys; print('{\"event\": \"log\", \"message\": \"hello\"}', flush=True); " \
                 "sys.stderr.write('Segmentation fault\\n'); sys.exit(139)"
        j = self.job(script, keep_log=keep)
        status = j.wait(timeout=30)
        self.assertEqual(status.state, "failed")
        self.assertIn("ended unexpectedly (exit status 139): Segmentation fault", status.error)
        self.assertIn(f"(log: {keep})", status.error)
        with open(keep) as f:
            self.assertEqual(f.read(), "Segmentation fault\n")
        self.assertEqual(status.messages, ["hello"])
        self.assertFalse(os.path.exists(j.folder))

    def test_cancel_stops_a_worker_that_ignores_sigterm(self):
        script = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('{}', flush=True); " \
                 "time.sleep(60)"
        j = self.job(script)
        time.sleep(0.3)
        started = time.monotonic()
        j.cancel()
        status = j.wait(timeout=10)
        self.assertEqual(status.state, "cancelled")
        self.assertLess(time.monotonic() - started, worker_process.CANCEL_GRACE_S + 1.5)
        self.assertFalse(os.path.exists(j.folder))

    def test_a_job_folder_written_in_slices_by_poll(self):
        # The worker starts once poll() has run `prepare` to its end; a Cancel meanwhile starts none.
        folder = tempfile.mkdtemp(prefix="autodt-job-")
        model = os.path.join(folder, "m")
        steps = []

        def prepare():
            for step in range(3):
                steps.append(step)
                yield
            yield from job_folder.write_job_slices(folder, data("source set", 2), data("target set", 2), model, {})
        script = "import json, sys; print(json.dumps({'event': 'done', 'result': {}}))"
        j = worker_process.WorkerJob(folder, [sys.executable, "-c", script], prepare=prepare(), model_dir=model)
        self.assertEqual((j.process, steps), (None, []))
        self.assertEqual(j.wait(timeout=30).state, "done")
        self.assertEqual((steps, j.model_dir), ([0, 1, 2], model))

        folder = tempfile.mkdtemp(prefix="autodt-job-")

        def endless():
            while True:
                yield
        j = worker_process.WorkerJob(folder, [sys.executable, "-c", script], model_dir=model, prepare=endless())
        self.assertEqual(j.poll().state, "running")
        j.cancel()
        self.assertEqual(j.wait(timeout=30).state, "cancelled")
        self.assertIsNone(j.process)
        self.assertFalse(os.path.exists(folder))

    def test_no_thread_of_its_own(self):
        # Blender's Python must run no thread of its own (core/slices.py): a job is followed by poll().
        before = __import__("threading").active_count()
        j = self.job("import json; print(json.dumps({'event': 'done', 'result': {}}))")
        self.assertEqual(__import__("threading").active_count(), before)
        self.assertEqual(j.wait(timeout=30).state, "done")

    def test_kill_stops_at_once(self):
        j = self.job("import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(60)")
        time.sleep(0.2)
        started = time.monotonic()
        j.cancel()
        j.kill()
        self.assertLess(time.monotonic() - started, 1.0)
        self.assertTrue(j.finished)
        self.assertEqual(j.status.state, "cancelled")
        self.assertIsNotNone(j.process.poll())
        self.assertFalse(os.path.exists(j.folder))

    def test_a_finished_job_removes_its_folder(self):
        j = self.job("print('{\"event\": \"done\", \"result\": {}}', flush=True)")
        self.assertEqual(j.wait(timeout=30).state, "done")
        self.assertFalse(os.path.exists(j.folder))


class PointCaches(unittest.TestCase):
    def test_files_follow_the_modifiers_that_play_them(self):
        folder = tempfile.mkdtemp()
        walk, run = os.path.join(folder, "Bar-walk-1.pc2"), os.path.join(folder, "Bar-run-2.pc2")
        for path in (walk, run):
            with open(path, "w") as f:
                f.write(os.path.basename(path))
        known = {walk, run}
        # Remove Results took walk's modifier: its file moves aside, run's stays.
        self.assertEqual(point_caches.reconcile(known, {run}), [walk])
        self.assertFalse(os.path.exists(walk))
        with open(point_caches.removed_path(walk)) as f:
            self.assertEqual(f.read(), "Bar-walk-1.pc2")
        # Undo brought the modifier back: so is its file.
        self.assertEqual(point_caches.reconcile(known, {walk, run}), [])
        self.assertTrue(os.path.isfile(walk))
        self.assertFalse(os.path.exists(point_caches.removed_path(walk)))
        # Both removed, the file left as saved: gone for good.
        self.assertEqual(point_caches.reconcile(known, set()), [run, walk])
        point_caches.purge(known, set())
        self.assertEqual(os.listdir(os.path.join(folder, point_caches.REMOVED_FOLDER)), [])
        self.assertEqual(sorted(os.listdir(folder)), [point_caches.REMOVED_FOLDER])


class ModelKeys(unittest.TestCase):
    def test_key_depends_on_every_input(self):
        src, tgt = data("s", 3), data("t", 2)
        key = cache.model_key(src, tgt, {"preset": "fast", "seed": 0})
        self.assertEqual(key, cache.model_key(data("s", 3), data("t", 2), {"seed": 0, "preset": "fast"}))
        self.assertNotEqual(key, cache.model_key(src, tgt, {"preset": "fast", "seed": 1}))
        self.assertNotEqual(key, cache.model_key(data("s", 3, offset=0.5), tgt, {"preset": "fast", "seed": 0}))
        self.assertNotEqual(key, cache.model_key(tgt, src, {"preset": "fast", "seed": 0}))
        folder = cache.model_folder("/m", "Tube", "Bar (copy)", "fast", key)
        self.assertEqual(folder, f"/m/Tube-to-Bar_copy-fast-{key[:12]}")

    def test_key_is_made_of_the_sets_digests(self):
        # The frame reader hands over a set with its digest computed in its own process: the key is the
        # same as for the set read here.
        src, tgt = data("s", 3), data("t", 2)
        given = shapes.ShapeData(src.label, src.names, src.shapes, src.faces, digest=src.digest())
        self.assertEqual(cache.model_key(given, tgt, {}), cache.model_key(data("s", 3), tgt, {}))
        self.assertNotEqual(data("s", 3).digest(), data("s", 2).digest())

    def test_model_named_after_its_sets_and_preset(self):
        key = "0123456789ab"
        self.assertEqual(cache.model_name(f"/m/Mannequin-to-Soldier-tiny-{key}"), "Mannequin to Soldier, Tiny")
        self.assertEqual(cache.model_name(f"/m/Tube-to-Bar-{key}/"), "Tube to Bar")  # before the preset was named
        self.assertEqual(cache.model_name("/elsewhere/my model"), "my model")


def frames_data(label, frames, moving_until, v=300):
    """An animated set whose vertices move with the frame until `moving_until`, then stand still."""
    out = [array.array("f", [k * 0.01 + 0.1 * min(f, moving_until) * (k % 3 == 0) for k in range(3 * v)])
           for f in frames]
    return shapes.ShapeData(label, [f"frame {f}" for f in frames], out, array.array("i", [0, 1, 2]),
                            frames=frames)


class PoseCheck(unittest.TestCase):
    def test_identical_frames_are_one_pose(self):
        self.assertEqual(pose_check.distinct_poses(frames_data("a", list(range(1, 11)), 3)), [0, 1, 2])
        self.assertEqual(len(pose_check.distinct_poses(frames_data("a", list(range(1, 11)), 10))), 10)

    def test_needed_poses_follow_the_choice(self):
        self.assertEqual(pose_check.needed_poses({"choice.validation": 0.15}), 5)
        self.assertEqual(pose_check.needed_poses({"choice.validation": 0.0}), 2)

    def test_warning_names_the_object_and_the_frames_to_use(self):
        data = frames_data("source set ('Xbot', frames 1-250)", list(range(1, 251)), 2)
        line = pose_check.pose_warning(data, 5, "source set", "Xbot", animated_frames=(0, 2))
        self.assertEqual(line, "source set: 'Xbot' shows only 2 different poses in frames 1-250 (training needs at "
                               "least 5): its animation covers frames 0-2 only; use those frames, or an animation "
                               "with more movement")
        line = pose_check.pose_warning(frames_data("x", list(range(10, 20)), 12), 5, "target set", "Bar")
        self.assertIn("it moves only in frames 10-12", line)
        self.assertIsNone(pose_check.pose_warning(frames_data("x", list(range(10, 20)), 30), 5, "target set", "Bar"))

    def test_shape_sets_are_told_to_add_poses(self):
        line = pose_check.pose_warning(data("target set ('Bar')", 3, offset=0.0), 5, "target set")
        self.assertEqual(line, "target set ('Bar') holds only 3 different poses among its 3 shapes "
                               "(training needs at least 5); add poses that differ")


class Timings(unittest.TestCase):
    def test_estimates_come_from_runs_here(self):
        folder = tempfile.mkdtemp()
        self.assertIsNone(timings.estimate(folder, "fast", (40, 500, 40, 250)))
        timings.record(folder, "fast", (40, 500, 40, 250), 20.0)
        timings.record(folder, "tiny", (40, 500, 40, 250), 50.0)
        self.assertEqual(timings.estimate(folder, "fast", (40, 500, 40, 250)), (20.0, True))
        seconds, measured = timings.estimate(folder, "fast", (80, 500, 80, 250))  # twice the work
        self.assertEqual((round(seconds), measured), (40, False))
        self.assertIsNone(timings.estimate(folder, "paper", (40, 500, 40, 250)))
        with open(os.path.join(folder, timings.FILE_NAME), "w") as f:
            f.write("not json")
        self.assertIsNone(timings.estimate(folder, "fast", (40, 500, 40, 250)))


class Deformers(unittest.TestCase):
    def test_shown_deforming_modifiers_but_ours(self):
        stack = [("Armature", "ARMATURE", True), ("Subdivision", "SUBSURF", True), ("Lattice", "LATTICE", False),
                 ("AutoDT walk", "MESH_CACHE", True), ("Smooth", "SMOOTH", True)]
        names = deformers.moving_modifiers(stack, "AutoDT ")
        self.assertEqual(names, ["Armature", "Smooth"])
        self.assertEqual(deformers.describe(stack, ["Armature"]), "its armature modifier 'Armature'")
        self.assertEqual(deformers.describe(stack, names), "its modifiers 'Armature' and 'Smooth'")


class NextStep(unittest.TestCase):
    def test_follows_where_the_scene_stands(self):
        self.assertIn("choose the Source and Target", next_step.next_step(False, False, None, False))
        self.assertIn("press Train", next_step.next_step(True, False, "Bar", False))
        self.assertIn("press Transfer to animate 'Bar'", next_step.next_step(True, True, "Bar", False))
        self.assertIn("Remove takes it away", next_step.next_step(True, True, "Bar", True))


class FrameReading(unittest.TestCase):
    """The host side of the frame reader, with a stand-in reader (a Python script printing its events)."""

    def reader(self, body):
        folder = tempfile.mkdtemp()
        requests = [frame_reading.FrameRequest("source", "source set", "Xbot", [1, 2, 3])]
        frame_reading.write_request(folder, requests)
        script = os.path.join(tempfile.mkdtemp(), "reader.py")
        with open(script, "w") as f:
            f.write(f"import json, os, sys, time\nsys.path.insert(0, {os.path.dirname(HERE)!r} + '/addon')\n"
                    f"folder = sys.argv[1]\n{body}")
        return folder, frame_reading.ReadJob(folder, [sys.executable, script], requests=requests)

    def test_progress_and_result(self):
        folder, job = self.reader(
            "from autodt_blender.core import frame_reading, shapes\nimport array\n"
            "for i in (1, 2, 3):\n"
            "    print(json.dumps({'event': 'progress', 'done': i, 'total': 3, 'frame': i}), flush=True)\n"
            "data = shapes.ShapeData('source set', ['a', 'b', 'c'], [array.array('f', [i] * 9) for i in range(3)],"
            " array.array('i', [0, 1, 2]), frames=[1, 2, 3])\n"
            "frame_reading.write_result(folder, {'source': data})\nprint('{\"event\": \"done\"}')\n")
        self.assertEqual(job.wait(timeout=30), "done")
        self.assertEqual((job.done, job.total, job.frame), (3, 3, 3))
        data = job.sets["source"]
        self.assertEqual((len(data), data.frames, list(data.shapes[2])), (3, [1, 2, 3], [2.0] * 9))
        self.assertFalse(os.path.exists(folder))

    def test_what_it_wrote_is_read_in_slices_without_a_thread(self):
        # 3 sets of 40 shapes of 2000 vertices: several slices of npy.CHUNK_BYTES (made small here).
        chunk, npy.CHUNK_BYTES = npy.CHUNK_BYTES, 64 << 10
        self.addCleanup(setattr, npy, "CHUNK_BYTES", chunk)
        before = __import__("threading").active_count()
        folder, job = self.reader(
            "from autodt_blender.core import frame_reading, shapes\nimport array\n"
            "sets = {key: shapes.ShapeData(key, [str(i) for i in range(40)], "
            "[array.array('f', [i] * 6000) for i in range(40)], array.array('i', [0, 1, 2]), frames=list(range(40)))"
            " for key in ('a', 'b', 'c')}\n"
            "frame_reading.write_result(folder, sets)\nprint('{\"event\": \"done\"}')\n")
        self.assertEqual(__import__("threading").active_count(), before)
        self.assertEqual(job.wait(timeout=30), "done", job.error)
        self.assertEqual(sorted(job.sets), ["a", "b", "c"])
        self.assertEqual(list(job.sets["c"].shapes[39][:3]), [39.0] * 3)
        self.assertEqual(len(job.sets["b"]), 40)

    def test_an_error_line_fails_the_job(self):
        folder, job = self.reader("print(json.dumps({'event': 'error', 'message': 'no frames'}))\nsys.exit(1)\n")
        self.assertEqual((job.wait(timeout=30), job.error), ("failed", "no frames"))
        self.assertFalse(os.path.exists(folder))

    def test_a_crash_names_the_exit_status(self):
        _, job = self.reader("sys.stderr.write('segfault here\\n')\nos._exit(7)\n")
        self.assertEqual(job.wait(timeout=30), "failed")
        self.assertEqual(job.error, "the frame reader ended unexpectedly (exit status 7): segfault here")

    def test_cancel_stops_it_at_once(self):
        folder, job = self.reader("print(json.dumps({'event': 'progress', 'done': 1, 'total': 3, 'frame': 1}), "
                                  "flush=True)\ntime.sleep(60)\n")
        while job.poll() == "running" and job.done == 0:
            time.sleep(0.02)
        started = time.monotonic()
        job.cancel()
        self.assertLess(time.monotonic() - started, 1.0)
        self.assertEqual(job.state, "cancelled")
        self.assertIsNotNone(job.process.poll())
        self.assertFalse(os.path.exists(folder))

    def test_frames_in_order_once(self):
        requests = [frame_reading.FrameRequest("source", "", "A", [3, 1, 2]),
                    frame_reading.FrameRequest("target", "", "B", [2, 5])]
        self.assertEqual(frame_reading.frames_in_order(requests), [1, 2, 3, 5])


class Interpreter(unittest.TestCase):
    def test_finds_a_python_of_this_version(self):
        python = worker_process.find_python()
        self.assertIsNotNone(python)
        out = __import__("subprocess").run([python, "-c", "import sys; print(*sys.version_info[:2])"],
                                           capture_output=True, text=True).stdout.split()
        self.assertEqual(tuple(int(x) for x in out), tuple(sys.version_info[:2]))
        self.assertIsNone(worker_process.find_python(version=(2, 1), candidates=[python]))


if __name__ == "__main__":
    if "bpy" in sys.modules:
        sys.path.insert(0, HERE)
        import helpers
        helpers.run(Npy, Slices, SetChecks, JobFiles, Progress, WorkerProcess, PointCaches, ModelKeys, PoseCheck, Timings,
                    Deformers, NextStep, FrameReading, Interpreter)
    else:
        unittest.main()
