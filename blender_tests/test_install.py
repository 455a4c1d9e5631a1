"""scripts/package-addon.sh and scripts/install-addon.sh: the zip holds the add-on and the native
module, and installing it enables the add-on in a (temporary) user configuration."""

import os
import subprocess
import sys
import unittest
import zipfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402


class Install(unittest.TestCase):
    def test_zip_contents(self):
        with zipfile.ZipFile(os.path.join(helpers.BUILD, "autodt_blender.zip")) as z:
            names = z.namelist()
        self.assertIn("autodt_blender/__init__.py", names)
        self.assertIn("autodt_blender/worker.py", names)
        self.assertIn("autodt_blender/autodt/__init__.py", names)
        self.assertTrue(any(n.startswith("autodt_blender/autodt/_autodt.cpython-") for n in names), names)
        self.assertFalse(any("__pycache__" in n for n in names))
        self.assertIn("autodt_blender/blender_manifest.toml", names)

    def test_manifest_for_blender_4_2_agrees_with_bl_info(self):
        import ast
        import tomllib
        with zipfile.ZipFile(os.path.join(helpers.BUILD, "autodt_blender.zip")) as z:
            manifest = tomllib.loads(z.read("autodt_blender/blender_manifest.toml").decode())
            init = z.read("autodt_blender/__init__.py").decode()
        bl_info = next(ast.literal_eval(node.value) for node in ast.parse(init).body
                       if isinstance(node, ast.Assign) and node.targets[0].id == "bl_info")
        for key in ("schema_version", "id", "version", "name", "tagline", "maintainer", "type",
                    "blender_version_min", "license"):
            self.assertIn(key, manifest)
        self.assertEqual(manifest["id"], "autodt_blender")
        self.assertEqual(manifest["type"], "add-on")
        self.assertEqual(manifest["version"], ".".join(map(str, bl_info["version"])))
        self.assertEqual(manifest["name"], bl_info["name"])
        self.assertLessEqual(len(manifest["tagline"]), 64)
        self.assertTrue(all(l.startswith("SPDX:") for l in manifest["license"]))
        self.assertIn("files", manifest["permissions"])

    def test_install_enables_for_the_user(self):
        home = helpers.temp_dir()
        env = dict(os.environ, BLENDER_USER_CONFIG=os.path.join(home, "config"),
                   BLENDER_USER_SCRIPTS=os.path.join(home, "scripts"), BLENDER=helpers.BLENDER)
        out = subprocess.run(["bash", os.path.join(helpers.ROOT, "scripts", "install-addon.sh")], env=env,
                             capture_output=True, text=True, timeout=300)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        self.assertIn("AutoDT installed and enabled", out.stdout)
        self.assertTrue(os.path.isfile(os.path.join(home, "scripts", "addons", "autodt_blender", "native.py")))
        check = subprocess.run(
            [helpers.BLENDER, "--background", "--python-exit-code", "1", "--python-expr",
             "import bpy, sys; import autodt_blender.native as n; "
             "sys.exit(0 if 'autodt_blender' in bpy.context.preferences.addons and not n.problem() else 1)"],
            env=env, capture_output=True, text=True, timeout=120)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)


helpers.run(Install)
