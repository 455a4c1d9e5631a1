"""Train (tiny preset, through the real background worker) and transfer end to end on the sample
scene; model reuse, copies, cancel, and the model-related bad inputs."""

import json
import os
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402

helpers.enable_addon()
from autodt_blender import native, operators, pipeline, scene_io  # noqa: E402
from autodt_blender.core import frame_reading  # noqa: E402
from autodt_blender.core import cache, point_caches  # noqa: E402

MODELS = helpers.temp_dir()
FRAMES = helpers.FRAMES


def configure():
    helpers.open_sample_scene()
    if not hasattr(bpy.context.scene, "autodt"):
        helpers.enable_addon()
    s = bpy.context.scene.autodt
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Tube"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Tube"]
    s.preset, s.seed, s.models_dir, s.hyper = "tiny", 1, MODELS, helpers.TRAIN_OVERRIDES
    return s


def run_job():
    """Runs the job Train started to its end (timers do not run in background mode) and applies it."""
    job = operators.state.job
    status = job.wait(timeout=600)
    operators.finish_job(job)
    return job, status


def keys_of(obj):
    return obj.data.shape_keys.key_blocks


class TrainAndTransfer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        settings = configure()
        started = time.monotonic()
        if bpy.ops.autodt.train() != {"FINISHED"}:
            raise RuntimeError(operators.message())
        job = operators.state.job
        deadline = time.monotonic() + 30
        while job.process is None and time.monotonic() < deadline:  # poll() writes the job folder in slices
            job.poll()
            time.sleep(0.05)
        with open(os.path.join(job.folder, "job.json")) as f:
            cls.job_options = json.load(f)["options"]
        cls.job, cls.status = run_job()
        print(f"trained through the worker in {time.monotonic() - started:.1f} s", flush=True)
        cls.model_dir = settings.model_dir
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(MODELS, "trained.blend"), copy=True)

    def setUp(self):
        bpy.ops.wm.open_mainfile(filepath=os.path.join(MODELS, "trained.blend"))
        self.settings = bpy.context.scene.autodt

    def test_training_finished_and_set_the_model(self):
        self.assertEqual(self.status.state, "done", self.status.error)
        self.assertTrue(self.model_dir.startswith(MODELS))
        self.assertTrue(os.path.isdir(self.model_dir))
        self.assertFalse(os.path.exists(self.job.folder))  # job folder removed after success
        self.assertGreater(self.status.iteration, 0)

    def test_transfer_writes_one_keyed_shape_key_per_frame(self):
        bar = bpy.data.objects["Bar"]
        before = [(kb.name, list(scene_io.coordinates(kb.data))) for kb in keys_of(bar)]
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        blocks = keys_of(bar)
        self.assertEqual(len(blocks), len(before) + FRAMES)
        self.assertEqual([(kb.name, list(scene_io.coordinates(kb.data))) for kb in list(blocks)[:len(before)]],
                         before)
        new = [kb for kb in blocks if kb.name.startswith("autodt ")]
        self.assertEqual([kb.name for kb in new], [f"autodt Tube {f:04d}" for f in range(1, FRAMES + 1)])
        for kb in new:
            self.assertEqual(len(kb.data), len(bar.data.vertices))
        # The keys differ from the rest shape and from each other (the animation moves).
        rest = scene_io.coordinates(blocks[0].data)
        k1, k20 = scene_io.coordinates(new[0].data), scene_io.coordinates(new[19].data)
        self.assertGreater(max(abs(a - b) for a, b in zip(k1, rest)), 1e-3)
        self.assertGreater(max(abs(a - b) for a, b in zip(k1, k20)), 1e-3)
        action = bar.data.shape_keys.animation_data.action
        for frame in (1, 20, FRAMES):
            fcurve = action.fcurves.find(f'key_blocks["autodt Tube {frame:04d}"].value')
            self.assertEqual([tuple(p.co) for p in fcurve.keyframe_points],
                             [(frame - 1, 0.0), (frame, 1.0), (frame + 1, 0.0)])
            self.assertEqual({p.interpolation for p in fcurve.keyframe_points}, {"CONSTANT"})
            bpy.context.scene.frame_set(frame)
            shown = [kb.name for kb in new if kb.value > 0.5]
            self.assertEqual(shown, [f"autodt Tube {frame:04d}"])
        # Transferring again replaces the result instead of adding to it.
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        self.assertEqual(len(keys_of(bar)), len(before) + FRAMES)

    def test_transfer_onto_a_copy_leaves_the_target_alone(self):
        bar = bpy.data.objects["Bar"]
        count = len(keys_of(bar))
        self.settings.result_mode = "COPY"
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        copy = bpy.data.objects["Bar (autodt)"]
        self.assertEqual(len(keys_of(bar)), count)
        self.assertEqual(len(keys_of(copy)), count + FRAMES)
        self.assertIsNot(copy.data, bar.data)

    def test_training_again_reuses_the_model(self):
        operators.set_message("", "")
        self.assertEqual(bpy.ops.autodt.train(), {"FINISHED"})
        self.assertIsNone(operators.state.job)
        self.assertIn("reused the model", operators.message()[1])
        self.assertEqual(self.settings.model_dir, self.model_dir)

    def test_the_configuration_is_resolved_once_for_key_and_worker(self):
        plan = pipeline.model_for(self.settings, bpy.context)
        self.assertTrue(plan.ready)
        self.assertEqual(plan.folder, self.model_dir)
        options = plan.options
        # Every key of the preset, the overrides applied, and the same dict named the model folder.
        self.assertLessEqual(set(native.preset_options("tiny")), set(options))
        self.assertEqual(options["vae.iterations"], 30)
        self.assertEqual(options["seed"], 1)
        self.assertTrue(self.model_dir.endswith(cache.model_key(plan.source, plan.target, options)[:12]))
        self.assertEqual(TrainAndTransfer.job_options, options)  # what the worker was given

    def test_saved_model_is_found_and_a_changed_option_forgets_it(self):
        self.settings.model_dir = ""
        self.assertEqual(operators.refresh_model(bpy.context.scene), self.model_dir)
        self.settings.seed = 5
        self.assertEqual(operators.refresh_model(bpy.context.scene), "")
        self.settings.seed = 1
        self.assertEqual(operators.refresh_model(bpy.context.scene), self.model_dir)

    def test_live_preview_shows_the_transfer_of_the_current_frame(self):
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        bar = bpy.data.objects["Bar"]
        expected = list(scene_io.coordinates(keys_of(bar)["autodt Tube 0020"].data))
        bpy.context.scene.frame_set(20)
        self.settings.live_preview = True
        preview = keys_of(bar)[scene_io.PREVIEW_KEY]
        self.assertLess(max(abs(a - b) for a, b in zip(scene_io.coordinates(preview.data), expected)), 1e-5)
        self.assertTrue(keys_of(bar)["autodt Tube 0020"].mute)  # the baked result hidden meanwhile
        bpy.context.scene.frame_set(21)  # the frame-change handler follows
        expected = list(scene_io.coordinates(keys_of(bar)["autodt Tube 0021"].data))
        self.assertLess(max(abs(a - b) for a, b in zip(scene_io.coordinates(preview.data), expected)), 1e-5)
        self.settings.live_preview = False
        self.assertNotIn(scene_io.PREVIEW_KEY, keys_of(bar))
        self.assertFalse(keys_of(bar)["autodt Tube 0020"].mute)

    def test_remove_results(self):
        bar = bpy.data.objects["Bar"]
        count = len(keys_of(bar))
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        self.assertEqual(bpy.ops.autodt.remove_results(), {"FINISHED"})
        self.assertEqual(len(keys_of(bar)), count)
        self.assertEqual(operators.message()[1], f"removed {FRAMES} shape keys from 'Bar'")

    def test_point_cache_file_goes_aside_with_remove_results_and_for_good_once_left_saved(self):
        self.settings.output_kind = "POINT_CACHE"
        self.settings.cache_dir = helpers.temp_dir()
        self.assertEqual(bpy.ops.autodt.transfer(), {"FINISHED"})
        bar = bpy.data.objects["Bar"]
        path = scene_io.point_cache_path(bar, bar.modifiers["AutoDT Tube"])
        self.assertTrue(os.path.isfile(path))
        self.assertEqual(bpy.ops.autodt.remove_results(), {"FINISHED"})
        self.assertFalse(os.path.exists(path))
        self.assertTrue(os.path.isfile(point_caches.removed_path(path)))
        self.assertEqual(operators.message()[1], "removed 1 Mesh Cache modifier from 'Bar'; its file moved to 'removed'")
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(helpers.temp_dir(), "removed.blend"))
        bpy.ops.wm.read_homefile()  # leaving a saved file: no undo step can want it any more
        self.assertFalse(os.path.exists(point_caches.removed_path(path)))

    def test_load_model(self):
        self.settings.model_dir = ""
        self.assertEqual(bpy.ops.autodt.load_model(directory=self.model_dir), {"FINISHED"})
        self.assertEqual(self.settings.model_dir, self.model_dir)
        self.assertIn("source 530 vertices, target 254 vertices", operators.message()[1])

    def error(self, operator):
        operators.set_message("", "")
        with self.assertRaises(RuntimeError) as raised:
            operator()
        level, text = operators.message()
        self.assertEqual(level, "ERROR")
        self.assertEqual(str(raised.exception).strip(), f"Error: {text}")
        return text

    def test_animation_of_another_mesh(self):
        self.settings.animation.kind, self.settings.animation.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
        text = self.error(bpy.ops.autodt.transfer)
        self.assertEqual(text, "the model was trained for other meshes: its source has 530 vertices but the "
                               "animation ('Bar') ('Basis') has 254")

    def test_result_object_of_another_mesh(self):
        verts, faces = helpers.grid()
        self.settings.result_object = helpers.mesh_object("Cube", verts, faces)
        text = self.error(bpy.ops.autodt.transfer)
        self.assertEqual(text, "the model was trained for other meshes: its target has 254 vertices but 'Cube' has 8")

    def test_load_model_from_a_folder_without_model(self):
        folder = tempfile.mkdtemp()
        self.assertIn(folder, self.error(lambda: bpy.ops.autodt.load_model(directory=folder)))
        self.assertEqual(self.settings.model_dir, self.model_dir)


class Cancel(unittest.TestCase):
    def test_cancel_ends_the_worker_within_two_seconds(self):
        settings = configure()
        settings.seed = 2  # another model than the one trained above
        settings.hyper = "vae.iterations=100000"  # long enough to be cancelled for sure
        self.assertEqual(bpy.ops.autodt.train(), {"FINISHED"})
        job = operators.state.job
        deadline = time.monotonic() + 120
        while job.poll().iteration == 0 and not job.finished and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertFalse(job.finished, job.status.error)
        started = time.monotonic()
        self.assertEqual(bpy.ops.autodt.cancel(), {"FINISHED"})
        status = job.wait(timeout=10)
        took = time.monotonic() - started
        operators.finish_job(job)
        print(f"cancel took {took:.2f} s", flush=True)
        self.assertEqual(status.state, "cancelled")
        self.assertLess(took, 2.0)
        self.assertIsNotNone(job.process.poll())  # the worker has exited
        self.assertFalse(os.path.exists(job.folder))
        self.assertIn("Training cancelled", operators.message()[1])
        self.assertIsNone(operators.state.job)


class CancelReading(unittest.TestCase):
    """Cancel while the frame reader reads, with a stand-in reader (a Python script printing its count and
    then waiting, as the reader does while it writes what it read): the message says how far it was."""

    def reading(self, done):
        folder = tempfile.mkdtemp()
        requests = [frame_reading.FrameRequest("animation", "animation", "Tube", [1, 2, 3])]
        frame_reading.write_request(folder, requests)
        script = os.path.join(helpers.temp_dir(), "reader.py")
        with open(script, "w") as f:
            f.write(f"import json, time\nfor i in range(1, {done + 1}):\n"
                    f"    print(json.dumps({{'event': 'progress', 'done': i, 'total': 3, 'frame': i}}), flush=True)\n"
                    f"time.sleep(60)\n")
        job = frame_reading.ReadJob(folder, [sys.executable, script], requests=requests)
        deadline = time.monotonic() + 30
        while job.poll() == "running" and job.done < done and time.monotonic() < deadline:
            time.sleep(0.02)
        self.assertEqual((job.state, job.done), ("running", done))
        return job

    def test_the_message_says_whether_every_frame_was_read(self):
        for done, text in ((1, "Reading cancelled at frame 1 of 3"),
                           (3, "Reading cancelled after all 3 frames were read, before they were taken in; nothing "
                               "was kept")):
            with self.subTest(done=done):
                job = self.reading(done)
                operators.state.reading, operators.state.reading_for = job, operators.READ_TO_TRAIN
                self.assertEqual(bpy.ops.autodt.cancel(), {"FINISHED"})
                self.assertEqual(operators.message()[1], text)
                self.assertEqual(job.state, "cancelled")
                self.assertIsNone(operators.state.reading)


class Disable(unittest.TestCase):
    def test_disabling_the_addon_stops_a_running_worker_and_ends_its_progress(self):
        settings = configure()
        settings.seed, settings.hyper = 3, "vae.iterations=100000"
        self.assertEqual(bpy.ops.autodt.train(), {"FINISHED"})
        job = operators.state.job
        while job.poll().iteration == 0 and not job.finished:
            time.sleep(0.05)
        operators.follow(job)  # what the Train operator's timer does: the window manager's progress begins
        self.assertTrue(operators.state.window_progress.shown)
        helpers.disable_addon()
        self.assertIsNotNone(job.process.poll())
        self.assertIsNone(operators.state.job)
        self.assertFalse(operators.state.window_progress.shown)


helpers.run(TrainAndTransfer, Cancel, CancelReading, Disable)
