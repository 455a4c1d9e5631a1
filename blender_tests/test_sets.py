"""Reading the three kinds of set out of a scene, writing results as keyed shape keys or a point cache,
removing them, the live preview's frame, and every bad input's message (shown in the panel by the
operators)."""

import array
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402

helpers.enable_addon()
from autodt_blender import native, operators, pipeline, scene_io  # noqa: E402


def keyed_cube(name, keys=3):
    verts, faces = helpers.grid()
    obj = helpers.mesh_object(name, verts, faces)
    obj.shape_key_add(name="Basis", from_mix=False)
    for k in range(1, keys):
        kb = obj.shape_key_add(name=f"k{k}", from_mix=False)
        kb.data[6].co.z += 0.1 * k
    return obj


class Sets(unittest.TestCase):
    def setUp(self):
        helpers.new_scene()
        self.settings = bpy.context.scene.autodt

    def read(self, spec, label="source set"):
        return scene_io.read_set(spec, label, bpy.context)

    def test_shape_keys(self):
        self.settings.source.object = keyed_cube("Cube", keys=3)
        d = self.read(self.settings.source)
        self.assertEqual(d.names, ["Basis", "k1", "k2"])
        self.assertEqual(d.vertex_count, 8)
        self.assertEqual(len(d.faces), 12 * 3)  # 6 quads, 2 triangles each
        self.assertAlmostEqual(d.shapes[2][6 * 3 + 2] - d.shapes[0][6 * 3 + 2], 0.2, places=5)
        s = native.shape_set(d)
        self.assertEqual((len(s), s.vertex_count, s.face_count), (3, 8, 12))

    def test_result_keys_are_not_part_of_a_set(self):
        obj = keyed_cube("Cube", keys=2)
        scene_io.write_result(obj, [array.array("f", [0.0] * 24)], [5], "walk")
        self.settings.source.object = obj
        self.assertEqual(self.read(self.settings.source).names, ["Basis", "k1"])

    def test_collection_of_objects_in_natural_order(self):
        coll = bpy.data.collections.new("Poses")
        bpy.context.scene.collection.children.link(coll)
        verts, faces = helpers.grid()
        for name, lift in (("pose10", 0.3), ("pose2", 0.2), ("pose1", 0.1)):
            obj = helpers.mesh_object(name, helpers.grid(lift=lift)[0], faces)
            bpy.context.scene.collection.objects.unlink(obj)
            coll.objects.link(obj)
        self.settings.source.kind = "OBJECTS"
        self.settings.source.collection = coll
        d = self.read(self.settings.source)
        self.assertEqual(d.names, ["pose1", "pose2", "pose10"])
        self.assertAlmostEqual(d.shapes[2][2], -0.7, places=5)

    def test_animated_object_over_a_frame_range(self):
        obj = keyed_cube("Anim", keys=2)
        kb = obj.data.shape_keys.key_blocks["k1"]
        kb.value = 0.0
        kb.keyframe_insert("value", frame=1)
        kb.value = 1.0
        kb.keyframe_insert("value", frame=5)
        obj.modifiers.new("Displace", "DISPLACE").strength = 0.0
        spec = self.settings.animation
        spec.kind, spec.object, spec.use_scene_range = "ANIMATION", obj, False
        spec.frame_start, spec.frame_end, spec.frame_step = 1, 5, 2
        bpy.context.scene.frame_set(3)
        d = self.read(spec, "animation")
        self.assertEqual(d.frames, [1, 3, 5])
        self.assertEqual(bpy.context.scene.frame_current, 3)  # restored
        z = [shape[6 * 3 + 2] for shape in d.shapes]
        self.assertAlmostEqual(z[2] - z[0], 0.1, places=5)
        self.assertTrue(z[0] < z[1] < z[2])

    def test_write_result_keys_each_frame_and_keeps_existing_keys(self):
        obj = keyed_cube("Target", keys=3)
        before = [(kb.name, list(scene_io.coordinates(kb.data))) for kb in obj.data.shape_keys.key_blocks]
        results = [array.array("f", [float(f)] * 24) for f in range(3)]
        names = scene_io.write_result(obj, results, [10, 11, 12], "walk")
        self.assertEqual(names, ["autodt walk 0010", "autodt walk 0011", "autodt walk 0012"])
        blocks = obj.data.shape_keys.key_blocks
        self.assertEqual([(kb.name, list(scene_io.coordinates(kb.data))) for kb in list(blocks)[:3]], before)
        scene = bpy.context.scene
        for frame, name in zip([10, 11, 12], names):
            scene.frame_set(frame)
            values = {kb.name: kb.value for kb in blocks if kb.name.startswith("autodt")}
            self.assertEqual(values, {n: (1.0 if n == name else 0.0) for n in names})
        fcurve = obj.data.shape_keys.animation_data.action.fcurves.find('key_blocks["autodt walk 0011"].value')
        self.assertEqual({p.interpolation for p in fcurve.keyframe_points}, {"CONSTANT"})
        # Writing again replaces this result's keys, not the others (on a copy of the mesh, which then
        # takes its place and its name).
        mesh_name = obj.data.name
        scene_io.write_result(obj, results[:2], [10, 11], "walk")
        self.assertEqual([kb.name for kb in obj.data.shape_keys.key_blocks],
                         ["Basis", "k1", "k2", "autodt walk 0010", "autodt walk 0011"])
        self.assertEqual(obj.data.name, mesh_name)
        self.assertEqual(len(bpy.data.meshes), 1)

    def test_copy_has_its_own_mesh_and_action(self):
        obj = keyed_cube("Target", keys=2)
        copy = scene_io.make_copy(obj, bpy.context)
        scene_io.write_result(copy, [array.array("f", [0.0] * 24)], [1], "walk")
        self.assertEqual(len(obj.data.shape_keys.key_blocks), 2)
        self.assertEqual(len(copy.data.shape_keys.key_blocks), 3)
        self.assertIsNone(obj.data.shape_keys.animation_data)


    def key_state(self, obj):
        """What a cancelled writing must leave as it was: the mesh, its keys with their coordinates, the
        curves of its action, and the data-blocks there are."""
        keys = obj.data.shape_keys
        action = keys.animation_data.action if keys and keys.animation_data else None
        return (obj.data.name, [(kb.name, list(scene_io.coordinates(kb.data))) for kb in keys.key_blocks],
                sorted(fc.data_path for fc in action.fcurves) if action else None,
                len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.actions))

    def test_writing_closed_before_its_last_key_leaves_the_object_as_it_was(self):
        for shared in (False, True):  # a mesh of its own is written on a copy, a shared one in place
            with self.subTest(shared=shared):
                helpers.new_scene()
                obj = keyed_cube("Target", keys=3)
                scene_io.write_result(obj, [array.array("f", [1.0] * 24)] * 2, [1, 2], "walk")
                if shared:
                    other = bpy.data.objects.new("Twin", obj.data)
                    bpy.context.scene.collection.objects.link(other)
                before = self.key_state(obj)
                results = [array.array("f", [float(f)] * 24) for f in range(3)]
                writing = scene_io.write_result_slices(obj, iter(results), [1, 2, 3], "walk")
                next(writing)
                next(writing)
                staged = [kb.name for kb in obj.data.shape_keys.key_blocks if kb.name.endswith("(writing)")]
                self.assertEqual(len(staged), 2 if shared else 0, "staged keys shown on the mesh in the scene")
                writing.close()
                self.assertEqual(self.key_state(obj), before)

    def test_writing_a_result_with_too_few_frames_fails_and_leaves_the_object(self):
        obj = keyed_cube("Target", keys=2)
        before = self.key_state(obj)
        with self.assertRaisesRegex(ValueError, "2 results for 3 frames"):
            scene_io.write_result(obj, [array.array("f", [0.0] * 24)] * 2, [1, 2, 3], "walk")
        self.assertEqual(self.key_state(obj), before)

    def test_writing_closed_while_it_renames_finishes(self):
        obj = keyed_cube("Target", keys=2)
        writing = scene_io.write_result_slices(obj, iter([array.array("f", [0.0] * 24)] * 3), [1, 2, 3], "walk")
        for _ in range(4):  # three keys staged, then the first renamed
            next(writing)
        writing.close()
        self.assertEqual(scene_io.result_names(obj)[0], ["autodt walk 0001", "autodt walk 0002", "autodt walk 0003"])
        self.assertEqual(len(obj.data.shape_keys.animation_data.action.fcurves), 3)

    def test_point_cache_plays_each_frame_through_a_mesh_cache_modifier(self):
        obj = keyed_cube("Target", keys=2)
        rest = list(scene_io.coordinates(obj.data.vertices))
        frames = [5, 7, 9]  # every second frame
        results = [array.array("f", [c + 0.1 * (i + 1) for c in rest]) for i in range(3)]
        path = os.path.join(helpers.temp_dir(), "walk.pc2")
        modifier = scene_io.write_point_cache(obj, results, frames, "walk", path)
        self.assertEqual(os.path.getsize(path), 32 + 3 * 8 * 12)
        with open(path, "rb") as f:
            self.assertEqual(f.read(12), b"POINTCACHE2\0")
        self.assertEqual((modifier.name, modifier.type, modifier.cache_format), ("AutoDT walk", "MESH_CACHE", "PC2"))
        for frame, expected in zip(frames, results):
            bpy.context.scene.frame_set(frame)
            evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
            got = scene_io.coordinates(evaluated.to_mesh().vertices)
            evaluated.to_mesh_clear()
            self.assertLess(max(abs(a - b) for a, b in zip(got, expected)), 1e-6, f"frame {frame}")
        # Writing again replaces the modifier; Remove takes it and the result keys, not the object's keys.
        scene_io.write_point_cache(obj, results, frames, "walk", path)
        scene_io.write_result(obj, results, frames, "walk")
        self.assertEqual(scene_io.result_names(obj), (["autodt walk 0005", "autodt walk 0007", "autodt walk 0009"],
                                                      ["AutoDT walk"]))
        self.assertEqual(scene_io.remove_results(obj), (3, 1))
        self.assertEqual([kb.name for kb in obj.data.shape_keys.key_blocks], ["Basis", "k1"])
        self.assertEqual(len(obj.modifiers), 0)
        self.assertEqual(len(obj.data.shape_keys.animation_data.action.fcurves), 0)

    def test_current_shape_of_each_kind(self):
        scene = bpy.context.scene
        scene.frame_start = 1
        obj = keyed_cube("Walk", keys=3)
        self.settings.animation.object = obj
        depsgraph = bpy.context.evaluated_depsgraph_get()
        scene.frame_set(3)
        self.assertEqual(list(scene_io.current_shape(self.settings.animation, scene, depsgraph)),
                         list(scene_io.coordinates(obj.data.shape_keys.key_blocks["k2"].data)))
        scene.frame_set(4)
        self.assertIsNone(scene_io.current_shape(self.settings.animation, scene, depsgraph))
        scene_io.show_preview(obj, array.array("f", [1.0] * 24))
        self.assertEqual(obj.data.shape_keys.key_blocks[scene_io.PREVIEW_KEY].value, 1.0)
        # The preview's key is not part of the set.
        self.assertEqual(len(scene_io.read_set(self.settings.animation, "animation", bpy.context)), 3)
        scene_io.remove_preview(obj)
        self.assertNotIn(scene_io.PREVIEW_KEY, obj.data.shape_keys.key_blocks)


class BadInput(unittest.TestCase):
    def setUp(self):
        helpers.new_scene()
        self.settings = bpy.context.scene.autodt

    def message(self, operator=None):
        """Runs the Train operator (or `operator`); returns the panel's message, which must also be the
        operator's error report (in background mode a reported error raises RuntimeError)."""
        operators.set_message("", "")
        with self.assertRaises(RuntimeError) as raised:
            bpy.ops.autodt.train() if operator is None else operator()
        level, text = operators.message()
        self.assertEqual(str(raised.exception).strip(), f"Error: {text}")
        self.assertEqual(level, "ERROR")
        return text

    def test_no_object_chosen(self):
        self.assertEqual(self.message(), "source set: choose a mesh object with shape keys")

    def test_object_without_shape_keys_is_an_empty_set(self):
        verts, faces = helpers.grid()
        self.settings.source.object = helpers.mesh_object("Plain", verts, faces)
        self.assertEqual(self.message(), "source set is empty: 'Plain' has no shape keys")

    def test_one_shape_set(self):
        self.settings.source.object = keyed_cube("Source", keys=3)
        self.settings.target.object = keyed_cube("Lonely", keys=1)
        self.assertEqual(self.message(), "target set ('Lonely') has only 1 shape ('Basis'); a set needs at least 2 "
                                         "to learn deformations from")

    def test_objects_with_other_vertex_counts_are_named(self):
        coll = bpy.data.collections.new("Mixed")
        bpy.context.scene.collection.children.link(coll)
        verts, faces = helpers.grid()
        coll.objects.link(helpers.mesh_object("A", verts, faces))
        coll.objects.link(helpers.mesh_object("B", verts + [(0, 0, 3)], faces))
        self.settings.source.kind, self.settings.source.collection = "OBJECTS", coll
        self.assertEqual(self.message(), "source set (collection 'Mixed'): 'B' has 9 vertices but 'A' has 8; "
                                         "every shape of a set needs the same mesh")

    def test_empty_collection(self):
        coll = bpy.data.collections.new("Nothing")
        self.settings.source.kind, self.settings.source.collection = "OBJECTS", coll
        self.assertEqual(self.message(), "source set is empty: collection 'Nothing' has no mesh objects")

    def test_one_set_as_source_and_target(self):
        cube = keyed_cube("Same", keys=3)
        self.settings.source.object = self.settings.target.object = cube
        self.assertEqual(self.message(), "the source and target sets are the same (Same); choose two different "
                                         "characters")

    def test_unknown_override(self):
        self.settings.source.object = keyed_cube("Source", keys=3)
        self.settings.target.object = keyed_cube("Target", keys=3)
        self.settings.hyper = "vae.nope=1"
        self.assertIn("vae.nope", self.message())
        self.settings.hyper = "latent=0"  # out of range: checked before anything starts
        self.assertIn("'latent' must be an integer in [1, 4096], got 0", self.message())
        self.settings.hyper = "simnet.hubness=auto gan.iterations=7"
        self.assertEqual(pipeline.resolve_options(self.settings, bpy.context)["gan.iterations"], 7)
        self.settings.hyper = "vae.iterations"
        self.assertEqual(self.message(), "hyperparameters: expected KEY=VALUE, got 'vae.iterations'")
        self.settings.hyper = "seed=3"
        self.assertEqual(self.message(), "hyperparameters: 'seed' is an option of its own (Seed, Threads, Preset), "
                                         "not an override")

    def test_transfer_without_model(self):
        self.assertEqual(self.message(bpy.ops.autodt.transfer), "no model: train one or load a trained model first")

    def test_native_module_missing_or_for_another_python(self):
        saved = native.VENDORED_DIR
        try:
            native.VENDORED_DIR = os.path.join(tempfile.mkdtemp(), "autodt")
            self.assertIn("native module is missing", native._diagnose(ImportError("x")))
            self.assertIn("bash scripts/build.sh && bash scripts/install-addon.sh", native._diagnose(ImportError("x")))
            os.makedirs(native.VENDORED_DIR)
            open(os.path.join(native.VENDORED_DIR, "_autodt.cpython-310-x86_64-linux-gnu.so"), "w").close()
            text = native._diagnose(ImportError("x"))
            self.assertIn("built for another Python (_autodt.cpython-310-x86_64-linux-gnu.so)", text)
            self.assertIn(f"Blender runs Python {sys.version_info[0]}.{sys.version_info[1]}", text)
            self.assertIn("-DAUTODT_PYTHON_EXECUTABLE=", text)
        finally:
            native.VENDORED_DIR = saved


helpers.run(Sets, BadInput)
