"""scripts/batch_transfer.py as a user runs it: exit codes 0 / 1 / 2, output only on success, the
scene file never written, a cached model reused."""

import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402

SCENE = helpers.sample_scene_path()
WORK = helpers.temp_dir()
CACHE = os.path.join(WORK, "cache")


def batch(*args):
    out = subprocess.run([helpers.BLENDER, "--background", SCENE, "--factory-startup", "--python",
                          helpers.BATCH_SCRIPT, "--"] + list(args), capture_output=True, text=True, timeout=900)
    return out.returncode, out.stdout, out.stderr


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

        code, out, err = batch(*args)
        self.assertEqual(code, 0, out + err)
        self.assertIn("autodt: using the trained model", out)
        self.assertNotIn("autodt: training", out)

        # That model (Tube -> Bar) cannot transfer an animation of the Bar.
        (model,) = [os.path.join(CACHE, name) for name in os.listdir(CACHE)]
        code, out, err = batch("--source", "Bar", "--target", "Tube", "--animation", "Bar", "--model", model,
                               "--output", os.path.join(WORK, "swapped.blend"))
        self.assertEqual(code, 1, out + err)
        self.assertIn("the model was trained for other meshes: its source has 530 vertices but the animation", err)
        self.assertFalse(os.path.exists(os.path.join(WORK, "swapped.blend")))

    def test_unknown_object_fails_without_output(self):
        output = os.path.join(WORK, "never.blend")
        code, out, err = batch("--source", "Nope", "--target", "Bar", "--animation", "Tube", "--output", output)
        self.assertEqual(code, 1)
        self.assertIn("batch_transfer: --source: no object or collection named 'Nope'", err)
        self.assertFalse(os.path.exists(output))

    def test_not_a_mesh_fails(self):
        code, out, err = batch("--source", "Tube Rig", "--target", "Bar", "--animation", "Tube",
                               "--output", os.path.join(WORK, "x.blend"))
        self.assertEqual(code, 1)
        self.assertIn("--source: 'Tube Rig' is not a mesh object (it is of type ARMATURE)", err)

    def test_unknown_hyperparameter_fails(self):
        code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--set", "vae.nope=1",
                               "--cache", os.path.join(WORK, "other"), "--output", os.path.join(WORK, "y.blend"))
        self.assertEqual(code, 1, out + err)
        self.assertIn("unknown hyperparameter 'vae.nope'", err)

    def test_bad_arguments_exit_2(self):
        code, out, err = batch("--target", "Bar")
        self.assertEqual(code, 2)
        self.assertIn("the following arguments are required: --source, --animation, --output", err)
        code, out, err = batch("--source", "Tube", "--target", "Bar", "--animation", "Tube", "--output", "x.blend",
                               "--preset", "huge")
        self.assertEqual(code, 2)


helpers.run(Batch)
