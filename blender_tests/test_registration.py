"""The add-on registers its panel, operators, properties and preferences, and removes them again."""

import os
import re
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
        for op in ("train", "cancel", "transfer", "cancel_transfer", "load_model", "dismiss", "remove_results",
                   "add_override"):
            self.assertTrue(hasattr(bpy.ops.autodt, op), op)
        self.assertTrue(hasattr(bpy.context.scene, "autodt"))
        self.assertEqual(bpy.context.scene.autodt.preset, "fast")
        prefs = bpy.context.preferences.addons["autodt_blender"].preferences
        self.assertEqual(prefs.threads, 0)
        self.assertEqual(bpy.types.AUTODT_PT_panel.bl_category, "AutoDT")
        self.assertEqual(bpy.types.AUTODT_PT_panel.bl_space_type, "VIEW_3D")
        for panel in ("sets", "training", "transfer", "advanced"):
            self.assertEqual(getattr(bpy.types, f"AUTODT_PT_{panel}").bl_parent_id, "AUTODT_PT_panel")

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


    def test_every_property_and_operator_says_what_it_does(self):
        helpers.enable_addon()
        from autodt_blender import operators, properties
        for cls in properties.classes:
            for prop in cls.bl_rna.properties:
                if prop.identifier in ("rna_type", "name"):
                    continue
                self.assertTrue(prop.description.strip(), f"{cls.__name__}.{prop.identifier} has no tooltip")
        for cls in operators.classes:
            self.assertTrue((cls.__doc__ or "").strip(), f"{cls.__name__} has no tooltip")

    def test_batch_script_uses_no_ui_module(self):
        with open(os.path.join(helpers.ROOT, "scripts", "batch_transfer.py")) as f:
            text = f.read()
        self.assertIsNone(re.search(r"import[^\n]*\b(operators|ui)\b|autodt_blender\.(operators|ui)\b", text))
        self.assertIn("pipeline.model_for(", text)

    def test_no_api_removed_in_blender_4(self):
        """Dictionary context overrides (bpy.ops.x(dict, ...)) and blf.size's dpi are gone in 4.x: the
        add-on uses context.temp_override and sizes by version."""
        addon = os.path.join(helpers.ROOT, "addon", "autodt_blender")
        pattern = re.compile(r"bpy\.ops\.[a-z_]+\.[a-z_]+\(\s*(\{|override|ctx\b|context\.copy)")
        for folder, _, files in os.walk(addon):
            for name in files:
                if name.endswith(".py"):
                    text = open(os.path.join(folder, name)).read()
                    self.assertIsNone(pattern.search(text), name)
                    self.assertNotIn("import bgl", text, name)


class Wrapping(unittest.TestCase):
    """The panel's lines (ui.wrap, ui.fit; blf measures in background mode too)."""

    def test_a_file_name_breaks_after_its_own_separators(self):
        from autodt_blender import ui
        name = "Soldier-Mannequin-0123456789.pc2"
        text = f"wrote the point cache {name} and a Mesh Cache modifier on 'Soldier'"
        lines = ui.wrap(text, 90)
        self.assertTrue(all(ui._text_width(line) <= 90 for line in lines), lines)
        self.assertEqual("".join(lines).replace(" ", ""), text.replace(" ", ""))  # nothing lost or added
        breaks = [line.split(" ")[-1] for line in lines[:-1]]
        inside = [last for last in breaks if name.startswith(last) and last != name]
        self.assertTrue(inside, f"the name was not broken at all: {lines}")
        for last in inside:
            self.assertIn(last[-1], "-_/.", f"a line ends inside the name: {lines}")

    def test_fit_cuts_with_an_ellipsis(self):
        from autodt_blender import ui
        self.assertEqual(ui.fit("short", 200), "short")
        cut = ui.fit("Mannequin to Soldier, Tiny and more words", 80)
        self.assertTrue(cut.endswith("\u2026") and ui._text_width(cut) <= 80, cut)


helpers.run(Registration, Wrapping)
