"""The add-on registers its panel, operators, properties and preferences, and removes them again."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402


class Registration(unittest.TestCase):
    def tearDown(self):
        helpers.disable_addon()

    def test_enable_registers_everything(self):
        helpers.enable_addon()
        self.assertTrue(hasattr(bpy.types, "AUTODT_PT_panel"))
        for op in ("train", "cancel", "transfer", "load_model", "dismiss"):
            self.assertTrue(hasattr(bpy.ops.autodt, op), op)
        self.assertTrue(hasattr(bpy.context.scene, "autodt"))
        self.assertEqual(bpy.context.scene.autodt.preset, "fast")
        prefs = bpy.context.preferences.addons["autodt_blender"].preferences
        self.assertEqual(prefs.threads, 0)
        self.assertEqual(bpy.types.AUTODT_PT_panel.bl_category, "AutoDT")
        self.assertEqual(bpy.types.AUTODT_PT_panel.bl_space_type, "VIEW_3D")

    def test_disable_unregisters_and_reenable_works(self):
        helpers.enable_addon()
        helpers.disable_addon()
        self.assertFalse(hasattr(bpy.types, "AUTODT_PT_panel"))
        self.assertFalse(hasattr(bpy.types.Scene, "autodt"))
        self.assertNotIn("autodt_blender", bpy.context.preferences.addons)
        helpers.enable_addon()
        self.assertTrue(hasattr(bpy.types, "AUTODT_PT_panel"))

    def test_native_module_loads_in_blender(self):
        helpers.enable_addon()
        from autodt_blender import native
        self.assertEqual(native.problem(), "")
        self.assertTrue(hasattr(native.load(), "ShapeSet"))

    def test_only_native_py_imports_the_native_package(self):
        addon = os.path.join(helpers.ROOT, "addon", "autodt_blender")
        importers = []
        for folder, _, files in os.walk(addon):
            for name in files:
                if name.endswith(".py"):
                    text = open(os.path.join(folder, name)).read()
                    if "_autodt" in text or "import autodt" in text or '".autodt"' in text or "from .autodt" in text:
                        importers.append(os.path.relpath(os.path.join(folder, name), addon))
        self.assertEqual(importers, ["native.py"])


helpers.run(Registration)
