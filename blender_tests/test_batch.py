"""scripts/batch_transfer.py as a user runs it: exit codes 0 / 1 / 2, output only on success, the
scene file never written (not even as --output), a cached model reused, bad arguments refused before
anything runs, Ctrl-C (once or twice) and a failed training leaving no job folder and no worker; and
--batch: a cast of scene objects through the batch runner, its results on copies of the targets."""

import glob
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402

SCENE = helpers.sample_scene_path()
WORK = helpers.temp_dir()
CACHE = os.path.join(WORK, "cache")


def command(*args):
    return [helpers.BLENDER, "--background", SCENE, "--factory-startup", "--python", helpers.BATCH_SCRIPT,
            "--"] + list(args)


def batch(*args, env=None):
    out = subprocess.run(command(*args), capture_output=True, text=True, timeout=900, env=env)
    return out.returncode, out.stdout, out.stderr


def private_tmp():
    """An environment whose temporary folder (where job folders go) is a fresh one, and that folder."""
    folder = helpers.temp_dir()
    return dict(os.environ, TMPDIR=folder), folder


def processes_mentioning(text):
    """Pids of processes whose command line contains text (a worker's names its job folder)."""
    pids = []
    for cmdline in glob.glob("/proc/[0-9]*/cmdline"):
        try:
            with open(cmdline, "rb") as f:
                if text.encode() in f.read():
                    pids.append(int(cmdline.split("/")[2]))
        except OSError:
            pass
    return [p for p in pids if p != os.getpid()]


LONG = ["--source", "Tube", "--target", "Bar", "--animation", "Tube", "--preset", "tiny",
        "--set", "vae.iterations=100000"]


class Batch(unittest.TestCase):
    def test_success_then_reuse(self):
        output = os.path.join(WORK, "result.blend")
        mtime = os.path.getmtime(SCENE)
        args = ["--source", "Tube", "--target", "Bar", "--animation", "Tube", "--preset", "tiny", "--seed", "1",
                "--cache", CACHE, "--output", output] + [f"--set={kv}" for kv in helpers.TRAIN_OVERRIDES.split()]
        code, out, err = batch(*args)
        self.assertEqual(code, 0, out + err)
        n = helpers.SHAPES
        self.assertIn(f"autodt: training {n} source shapes (530 vertices) and {n} target shapes (254 vertices)", out)
        self.assertIn("autodt: [", out)  # progress lines
        self.assertIn(f"wrote {helpers.FRAMES} shape keys to 'Bar'; saved {output}", out)
        self.assertEqual(os.path.getmtime(SCENE), mtime)
        bpy.ops.wm.open_mainfile(filepath=output)
        keys = bpy.data.objects["Bar"].data.shape_keys.key_blocks
        self.assertEqual(len(keys), n + helpers.FRAMES)
        self.assertTrue(bpy.data.objects["Bar"].data.shape_keys.animation_data.action)

        export = os.path.join(WORK, "export")
        code, out, err = batch(*args, "--export", export)
        self.assertEqual(code, 0, out + err)
        self.assertIn("autodt: using the trained model", out)
        self.assertNotIn("autodt: training", out)
        for sub in ("source", "result"):
            self.assertEqual(len(os.listdir(os.path.join(export, sub))), helpers.FRAMES, sub)
        self.assertEqual([name for name in os.listdir(WORK) if ".tmp-" in name], [])

        # That model (Tube -> Bar) cannot transfer an animation of the Bar.
        (model,) = [os.path.join(CACHE, name) for name in os.listdir(CACHE)]
        code, out, err = batch("--source", "Bar", "--target", "Tube", "--animation", "Bar", "--model", model,
                               "--output", os.path.join(WORK, "swapped.blend"))
        self.assertEqual(code, 1, out + err)
        self.assertIn("the model was trained for other meshes: its source has 530 vertices but the animation", err)
        self.assertFalse(os.path.exists(os.path.join(WORK, "swapped.blend")))

    def test_modifiers_that_move_the_result_are_said_in_one_line(self):
        bpy.ops.wm.open_mainfile(filepath=SCENE)
        bpy.data.objects["Bar"].modifiers.new("Lift", "DISPLACE")
        scene = os.path.join(WORK, "lifted.blend")
        bpy.ops.wm.save_as_mainfile(filepath=scene, copy=True)
        args = [helpers.BLENDER, "--background", scene, "--factory-startup", "--python", helpers.BATCH_SCRIPT, "--",
                "--source", "Tube", "--target", "Bar", "--animation", "Tube", "--preset", "tiny", "--seed", "1",
                "--cache", os.path.join(WORK, "c_lifted")] + [f"--set={kv}" for kv in helpers.TRAIN_OVERRIDES.split()]
        out = subprocess.run(args + ["--output", os.path.join(WORK, "lifted_out.blend")], capture_output=True,
                             text=True, timeout=900)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        warnings = [line for line in out.stderr.splitlines() if "moves the result again" in line]
        self.assertEqual(warnings, ["batch_transfer: warning: 'Bar' has its displace modifier 'Lift', which moves the "
                                    "result again; --mute-deformers turns it off"])
        output = os.path.join(WORK, "muted.blend")
        out = subprocess.run(args + ["--mute-deformers", "--output", output], capture_output=True, text=True,
                             timeout=900)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        self.assertNotIn("moves the result again", out.stderr)
        self.assertIn("autodt: turned off 'Lift' on 'Bar'", out.stdout)
        bpy.ops.wm.open_mainfile(filepath=output)
        self.assertFalse(bpy.data.objects["Bar"].modifiers["Lift"].show_viewport)

    def test_too_few_poses_are_said_in_one_line(self):
        # The Tube without its shape keys is an animated source: frames past its crawl are one pose. The
        # line comes before training starts, which is then stopped (Ctrl-C twice).
        bpy.ops.wm.open_mainfile(filepath=SCENE)
        bpy.data.objects["Tube"].shape_key_clear()
        scene = os.path.join(WORK, "still.blend")
        bpy.ops.wm.save_as_mainfile(filepath=scene, copy=True)
        process = subprocess.Popen(
            [helpers.BLENDER, "--background", scene, "--factory-startup", "--python", helpers.BATCH_SCRIPT, "--",
             "--source", "Tube", "--target", "Bar", "--animation", "Tube", "--frames", "60:70", "--preset", "tiny",
             "--cache", os.path.join(WORK, "c_still"), "--output", os.path.join(WORK, "still_out.blend")],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        warnings = []
        for line in process.stderr:
            if "warning:" in line:
                warnings.append(line.rstrip("\n"))
                break
        process.send_signal(signal.SIGINT)
        time.sleep(0.1)
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)
        self.assertEqual(warnings, ["batch_transfer: warning: source set: 'Tube' shows only 1 different pose in frames "
                                    "60-70 (training needs at least 5): its animation covers frames 1-48 only; use "
                                    "those frames, or an animation with more movement"])

    def test_a_cast_from_the_scene(self):
        # The batch description of scripts/autodt_batch.py, its characters objects of the scene.
        overrides = ", ".join(f'"{k}" = {v}' for k, v in (kv.split("=") for kv in helpers.TRAIN_OVERRIDES.split()))
        cast = os.path.join(WORK, "cast.toml")
        with open(cast, "w") as f:
            f.write(f'models = "cast/models"\nresults = "cast/results"\n'
                    f'[training]\npreset = "tiny"\nseed = 1\nset = {{ {overrides} }}\n'
                    f'[characters.tube]\nexamples = {{ object = "Tube" }}\n'
                    f'animations = {{ crawl = {{ object = "Tube", frames = "3:8" }} }}\n'
                    f'[characters.bar]\nexamples = {{ object = "Bar" }}\n'
                    f'[[pairs]]\nsource = "tube"\ntarget = "bar"\n')
        output = os.path.join(WORK, "cast.blend")
        code, out, err = batch("--batch", cast, "--sequential", "--output", output)
        self.assertEqual(code, 0, out + err)
        self.assertIn("to do: 1 trainings, 1 transfers", out)
        self.assertIn("autodt: tube->bar/crawl: 6 shape keys on 'Bar crawl from tube'", out)
        bpy.ops.wm.open_mainfile(filepath=output)
        keys = bpy.data.objects["Bar crawl from tube"].data.shape_keys.key_blocks
        self.assertEqual([k.name for k in keys if k.name.startswith("autodt ")],
                         [f"autodt tube crawl {frame:04d}" for frame in range(3, 9)])
        self.assertFalse([k for k in bpy.data.objects["Bar"].data.shape_keys.key_blocks if k.name.startswith("autodt ")])

        # Again on its own output: nothing to train or transfer, the same copy updated, not another.
        out = subprocess.run([helpers.BLENDER, "--background", output, "--factory-startup", "--python",
                              helpers.BATCH_SCRIPT, "--", "--batch", cast, "--sequential", "--output",
                              os.path.join(WORK, "cast2.blend")], capture_output=True, text=True, timeout=900)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        self.assertIn("to do: 0 trainings, 0 transfers", out.stdout)
        bpy.ops.wm.open_mainfile(filepath=os.path.join(WORK, "cast2.blend"))
        self.assertEqual([o.name for o in bpy.data.objects if o.name.startswith("Bar crawl")], ["Bar crawl from tube"])

        # A character the scene does not have: one line naming the description and the key.
        with open(cast) as f:
            text = f.read().replace('object = "Bar"', 'object = "Nope"')
        with open(cast, "w") as f:
            f.write(text)
        code, out, err = batch("--batch", cast, "--sequential", "--output", os.path.join(WORK, "never.blend"))
        self.assertEqual(code, 2, out + err)
        self.assertEqual(err.strip().splitlines()[-1],
                         f"batch_transfer: {cast}: characters.bar.examples: no object 'Nope' in {SCENE}")
        self.assertFalse(os.path.exists(os.path.join(WORK, "never.blend")))

    def test_unknown_object_fails_without_output(self):
        output = os.path.join(WORK, "never.blend")
        code, out, err = batch("--source", "Nope", "--target", "Bar", "--animation", "Tube", "--output", output)
        self.assertEqual(code, 1)
        self.assertIn("batch_transfer: --source: no object or collection named 'Nope'", err)
        self.assertFalse(os.path.exists(output))

    def test_outputs_that_cannot_be_written_are_refused_before_training(self):
        env, tmp = private_tmp()
        folder = os.path.join(WORK, "a-folder.blend")
        os.makedirs(folder, exist_ok=True)
        export = os.path.join(WORK, "never-exported")
        code, out, err = batch(*LONG, "--cache", os.path.join(WORK, "c_outputs"), "--export", export,
                               "--output", folder, env=env)
        self.assertEqual(code, 2, out + err)
        self.assertEqual(err.strip().splitlines()[-1],
                         f"batch_transfer: --output {folder} is a folder: name the .blend file to write")
        self.assertNotIn("autodt: training", out)
        self.assertFalse(os.path.exists(export))
        self.assertEqual(os.listdir(folder), [])
        self.assertEqual(os.listdir(tmp), [])
        blocker = os.path.join(WORK, "export-file")
        with open(blocker, "w") as f:
            f.write("not a folder")
        output = os.path.join(WORK, "z.blend")
        code, out, err = batch(*LONG, "--cache", os.path.join(WORK, "c_outputs"), "--export", blocker,
                               "--output", output, env=env)
        self.assertEqual(code, 2, out + err)
        self.assertIn(f"batch_transfer: --export {blocker}: {blocker} is a file, not a folder", err)
        self.assertNotIn("autodt: training", out)
        self.assertFalse(os.path.exists(output))

    def test_target_collection_is_refused_in_one_line(self):
        bpy.ops.wm.open_mainfile(filepath=SCENE)
        poses = bpy.data.collections.new("Poses")
        bpy.context.scene.collection.children.link(poses)
        scene = os.path.join(WORK, "with_collection.blend")
        bpy.ops.wm.save_as_mainfile(filepath=scene, copy=True)
        output = os.path.join(WORK, "collection_out.blend")
        out = subprocess.run([helpers.BLENDER, "--background", scene, "--factory-startup", "--python",
                              helpers.BATCH_SCRIPT, "--", "--source", "Tube", "--target", "Poses", "--animation", "Tube",
                              "--output", output], capture_output=True, text=True, timeout=900)
        self.assertEqual(out.returncode, 1, out.stdout + out.stderr)
        self.assertIn("batch_transfer: --target: 'Poses' is a collection; the target is one mesh object", out.stderr)
        self.assertNotIn("Traceback", out.stderr)
        self.assertNotIn("autodt: training", out.stdout)
        self.assertFalse(os.path.exists(output))

    def test_not_a_mesh_fails(self):
        code, out, err = batch("--source", "Tube Rig", "--target", "Bar", "--animation", "Tube",
                               "--output", os.path.join(WORK, "x.blend"))
        self.assertEqual(code, 1)
        self.assertIn("--source: 'Tube Rig' is not a mesh object (it is of type ARMATURE)", err)

    def test_unknown_hyperparameter_fails(self):
        code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--set", "vae.nope=1",
                               "--cache", os.path.join(WORK, "other"), "--output", os.path.join(WORK, "y.blend"))
        self.assertEqual(code, 2, out + err)
        self.assertIn("unknown hyperparameter 'vae.nope'", err)
        self.assertNotIn("Traceback", err)
        code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--set", "latent=0",
                               "--cache", os.path.join(WORK, "other"), "--output", os.path.join(WORK, "y.blend"))
        self.assertEqual(code, 2, out + err)
        self.assertIn("'latent' must be an integer in [1, 4096], got 0", err)
        self.assertNotIn("autodt: training", out)

    def test_output_that_is_the_input_is_refused(self):
        mtime = os.path.getmtime(SCENE)
        for output in (SCENE, os.path.join(os.path.dirname(SCENE), ".", os.path.basename(SCENE))):
            code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--output", output)
            self.assertEqual(code, 2, out + err)
            self.assertIn("is the scene file itself; the input file is never written", err)
        self.assertEqual(os.path.getmtime(SCENE), mtime)

    def test_bad_numbers_are_usage_errors(self):
        base = ["--source", "Tube", "--target", "Bar", "--animation", "Tube", "--output", os.path.join(WORK, "n.blend")]
        for extra, text in ((["--frames", "a:b"], "expected START:END[:STEP] (whole numbers), got 'a:b'"),
                            (["--frames", "1:4:0"], "STEP must be at least 1"),
                            (["--frames", "9:4"], "END must not be before START"),
                            (["--threads", "-1"], "must be 0 or more, got -1"),
                            (["--seed", "-3"], "must be 0 or more, got -3")):
            code, out, err = batch(*(base + extra))
            self.assertEqual(code, 2, extra)
            self.assertIn(text, err)
            self.assertNotIn("Traceback", err)
        self.assertFalse(os.path.exists(os.path.join(WORK, "n.blend")))

    def test_same_source_and_target_refused_before_training(self):
        env, tmp = private_tmp()
        started = time.monotonic()
        code, out, err = batch("--source", "Bar", "--target", "Bar", "--animation", "Tube", "--output",
                               os.path.join(WORK, "same.blend"), env=env)
        self.assertEqual(code, 2, out + err)
        self.assertIn("--source and --target are both 'Bar'", err)
        self.assertNotIn("autodt: training", out)
        self.assertEqual(os.listdir(tmp), [])
        print(f"same-set refusal took {time.monotonic() - started:.1f} s", flush=True)

    def interrupted(self, signals):
        """Runs a long training, sends SIGINT `signals` times once progress shows; returns (code, err, tmp)."""
        env, tmp = private_tmp()
        output = os.path.join(WORK, f"interrupted{signals}.blend")
        process = subprocess.Popen(command(*LONG, "--cache", os.path.join(WORK, f"c{signals}"), "--output", output),
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        progress = threading.Event()
        lines = []

        def read():
            for line in process.stdout:
                lines.append(line)
                if line.startswith("autodt: [vae_source]"):
                    progress.set()
        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        self.assertTrue(progress.wait(300), "".join(lines))
        self.assertTrue(glob.glob(os.path.join(tmp, "autodt-job-*")))  # the job runs from there
        sent = time.monotonic()
        for _ in range(signals):
            process.send_signal(signal.SIGINT)
            time.sleep(0.1)
        code = process.wait(timeout=30)
        took = time.monotonic() - sent
        reader.join(5)
        err = process.stderr.read()
        print(f"{signals} Ctrl-C: exit {code} after {took:.1f} s", flush=True)
        self.assertLess(took, 10)
        self.assertFalse(os.path.exists(output))
        self.assertEqual(os.listdir(tmp), [], "job folders left behind")
        self.assertEqual(processes_mentioning(tmp), [], "a worker still runs")
        return code, err

    def test_one_ctrl_c_cancels_training(self):
        code, err = self.interrupted(1)
        self.assertEqual(code, 1, err)
        self.assertIn("batch_transfer: cancelled; nothing was written", err)

    def test_two_ctrl_c_stop_at_once(self):
        code, err = self.interrupted(2)
        self.assertNotEqual(code, 0, err)

    def test_failed_training_leaves_no_job_folder(self):
        env, tmp = private_tmp()
        blocker = os.path.join(WORK, "a-file")
        with open(blocker, "w") as f:
            f.write("not a folder")
        output = os.path.join(WORK, "failed.blend")
        code, out, err = batch(*LONG, "--model", os.path.join(blocker, "model"), "--output", output, env=env)
        self.assertEqual(code, 1, out + err)
        self.assertIn(blocker, err)
        self.assertFalse(os.path.exists(output))
        self.assertEqual(os.listdir(tmp), [])

    def test_bad_arguments_exit_2(self):
        code, out, err = batch("--target", "Bar")
        self.assertEqual(code, 2)
        self.assertIn("the following arguments are required: --source, --animation, --output", err)
        code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--output", "x.blend",
                               "--preset", "huge")
        self.assertEqual(code, 2)


helpers.run(Batch)
