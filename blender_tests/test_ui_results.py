"""The panel with an animated source, in a real Blender window (run under xvfb-run by run.sh): the
sample scene's Tube and Bar renamed "Mannequin" and "Soldier" (the names the issue saw cut), the
Mannequin's crawl on its rig as the source set and the animation, the Soldier's shape keys as the
target set.

- Frames past the end of the crawl are one pose: Train warns, names the object and the frames its
  animation covers; Train Anyway starts training (cancelled).
- Train reads the crawl in the frame reader, then trains; the model is named after its sets and
  preset, the preset's hint says the time measured, the message box cues the next step; reopening
  the file finds the model for the animated set again (read in the background).
- The message box keeps its height (Transfer does not move for a long message); an old error goes
  when a set changes, "Model ready" goes at once when the preset changes; the preview names its frame.
- Transfer of an animation not read yet reads it in the background first (one undo step).
- On a Copy: Transfer makes one copy and a second Transfer replaces its result; Remove deletes it
  (one undo step); New Copy Each Time keeps both.
- A Soldier with its own armature: the result moves again (measured), Use Point Cache and Mute fix it.
Screenshots in build/blender_tests/shots/3*_results_*.png."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402
from ui_driver import check, screenshot, settings, wait_for  # noqa: E402

import bpy  # noqa: E402

helpers.open_sample_scene()
helpers.enable_addon()
from autodt_blender import operators, scene_io  # noqa: E402
from autodt_blender import ui as panel  # noqa: E402

MODELS = helpers.temp_dir()
TRAIN, CANCEL, TRANSFER = "bpy.ops.autodt.train()", "bpy.ops.autodt.cancel()", "bpy.ops.autodt.transfer()"
TRAIN_ANYWAY, REMOVE = "bpy.ops.autodt.train(anyway=True)", "bpy.ops.autodt.remove_results()"
MUTE, POINT_CACHE = "bpy.ops.autodt.mute_deformers()", "bpy.ops.autodt.use_point_cache()"
PREVIEW = 'bpy.data.scenes["Scene"].autodt.live_preview'


def shown():
    """What the message box says now: (kind, text, offer)."""
    return panel.message_now(bpy.context)


def evaluated(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).to_mesh()
    try:
        return list(scene_io.coordinates(mesh.vertices))
    finally:
        obj.evaluated_get(depsgraph).to_mesh_clear()


def largest_difference(a, b):
    return max(abs(x - y) for x, y in zip(a, b))


def transfer():
    """Generator: presses Transfer and waits until it has written (the animation's frames may be read
    in the background first: undo and changes of the scene's data forget the frames read)."""
    operators.set_message("", "")
    yield from ui.press(TRANSFER)
    done = yield from wait_for(lambda: operators.message()[1].startswith("wrote"), 60)
    check(done, f"Transfer did not write: {operators.message()}")


def give_own_rig(obj):
    """An armature of one bone that lifts every vertex of obj by 0.3 from frame 1 on."""
    arm = bpy.data.objects.new(f"{obj.name} Rig", bpy.data.armatures.new(f"{obj.name} Rig"))
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    with bpy.context.temp_override(**ui.override(active_object=arm, object=arm)):
        bpy.ops.object.mode_set(mode="EDIT")
        bone = arm.data.edit_bones.new("Bone")
        bone.head, bone.tail = (0, 0, 0), (0, 0, 1)
        bpy.ops.object.mode_set(mode="OBJECT")
    group = obj.vertex_groups.new(name="Bone")
    group.add(range(len(obj.data.vertices)), 1.0, "REPLACE")
    modifier = obj.modifiers.new("Armature", "ARMATURE")
    modifier.object = arm
    pose = arm.pose.bones["Bone"]
    pose.location = (0.0, 0.3, 0.0)  # along the bone: up
    pose.keyframe_insert("location", frame=1)
    bpy.context.view_layer.objects.active = None


def steps():
    bpy.data.objects["Tube"].name = "Mannequin"
    bpy.data.objects["Bar"].name = "Soldier"
    s = settings()
    s.preset, s.models_dir = "tiny", MODELS
    s.source.kind, s.source.object = "ANIMATION", bpy.data.objects["Mannequin"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Soldier"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Mannequin"]
    bpy.context.view_layer.objects.active = None
    yield from ui.open_sidebar_tab()
    check((yield from wait_for(lambda: operators.state.reading is None and operators.state.read_sets, 60)),
          "the lookup did not read the crawl")
    kind, text, _ = shown()
    check(kind == "CUE" and text.startswith("Next: press Train."), f"cue before training: {shown()}")
    screenshot("30_results_idle.png")

    # Frames past the crawl's end: one pose, a warning naming the object and the frames to use.
    s.source.use_scene_range = False
    s.source.frame_start, s.source.frame_end = 60, 80
    yield from ui.press(TRAIN)
    check((yield from wait_for(lambda: operators.message()[0] == "WARNING", 60)), f"no warning: {operators.message()}")
    check(operators.state.job is None, "training started despite the warning")
    check(operators.message()[1].startswith("source set: 'Mannequin' shows only 1 different pose in frames 60-80 "
                                            "(training needs at least 5): its animation covers frames 1-48 only"),
          f"warning: {operators.message()}")
    yield 0.5
    screenshot("31_results_pose_warning.png")
    yield from ui.press(TRAIN_ANYWAY)
    check((yield from wait_for(lambda: operators.state.job is not None, 30)), f"Train Anyway: {operators.message()}")
    yield from ui.press(CANCEL)
    check((yield from wait_for(lambda: operators.state.job is None, 10)), "training did not stop")
    check(operators.message()[1].startswith("Training cancelled"), f"after Cancel: {operators.message()}")
    s.hyper = helpers.TRAIN_OVERRIDES  # the message was about the earlier options: it goes
    check(operators.message() == ("", ""), f"the message stayed after the options changed: {operators.message()}")

    # Train on the crawl: read in the frame reader, then trained; the main thread timed throughout.
    s.source.use_scene_range = True
    gaps = ui.MainThreadGaps()
    gaps.start()
    yield from ui.press(TRAIN)
    check((yield from wait_for(lambda: operators.state.job is not None, 60)), f"no training: {operators.message()}")
    check((yield from wait_for(lambda: operators.state.job is None, 600, 0.2)), "training did not end")
    yield from gaps.settled()
    gaps.stop()
    print(f"sample scene, Train to the end: the main thread's longest hold {1000 * gaps.longest:.0f} ms, the most "
          f"processor time in one {1000 * gaps.longest_cpu:.0f} ms (load {os.getloadavg()[0]:.1f}); holds over 0.3 s or "
          f"0.1 processor seconds (seconds, processor seconds, when): "
          f"{[h for h in gaps.holds if h[0] > 0.3 or h[1] > 0.1]}", flush=True)
    check(gaps.longest_cpu < 0.5, f"the main thread worked {gaps.longest_cpu:.2f} s at once while training")
    model = s.model_dir
    check(model and operators.model_name(model) == "Mannequin to Soldier, Tiny", f"model: {model!r}")
    yield 0.5
    lines = panel.wrap(f"Not trained yet for these sets. {panel.preset_hint(s, bpy.context)}", 1000)
    check("Tiny: about " in lines[0] and "(measured here)" in lines[0], f"preset hint after training: {lines}")
    kind, text, _ = shown()
    check(text == "Training finished: the model Mannequin to Soldier, Tiny is ready", f"after training: {shown()}")
    operators.set_message("", "")
    yield 0.3
    kind, text, _ = shown()
    check(kind == "CUE" and text.startswith("Model ready. Next: press Transfer"), f"cue: {shown()}")
    screenshot("32_results_trained.png")

    # The message box keeps its height: Transfer stays where it is, whatever the message.
    ui.scroll_sidebar(6)
    yield 0.5
    before = yield from ui.find_button(TRANSFER)
    operators.set_message("ERROR", "the model was trained for other meshes: its source has 530 vertices but the "
                                   "animation ('Soldier') ('Basis') has 254; choose the animation of the source "
                                   "character or train a model for these characters")
    yield 0.5
    after = yield from ui.find_button(TRANSFER)
    check(after == before, f"Transfer moved from {before} to {after} for a long message")
    screenshot("33_results_long_message.png")
    ui.scroll_sidebar(-6)
    s.preset = "fast"  # the error belonged to the earlier settings; the model is not for these
    check(operators.message() == ("", "") and s.model_dir == "",
          f"after the preset changed: {operators.message()}, model {s.model_dir!r}")
    s.preset = "tiny"
    check((yield from wait_for(lambda: s.model_dir == model, 30)), "the model was not found again")

    # A new session finds the model of the animated set: the lookup reads the crawl in the background.
    s.model_dir = ""
    path = os.path.join(MODELS, "reopened.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    yield 1.0  # the window's screen is rebuilt after the load
    yield from ui.open_sidebar_tab()
    s = settings()
    check((yield from wait_for(lambda: s.model_dir == model, 60)), f"reopening did not find the model: {s.model_dir!r}")
    screenshot("34_results_reopened.png")

    # The preview names its frame.
    yield from ui.press(PREVIEW)
    bpy.context.scene.frame_set(17)
    yield 0.5
    kind, text, _ = shown()
    check(kind == "PREVIEW" and text.startswith("Previewing frame 17 on 'Soldier'"), f"while previewing: {shown()}")
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("35_results_previewing.png")
    ui.scroll_sidebar(-20)
    yield 0.3
    yield from ui.press(PREVIEW)
    check(not s.live_preview, "Preview did not go off")

    # An animation not read yet: Transfer reads its frames in the background, then writes (one undo step).
    s.animation.use_scene_range = False
    s.animation.frame_start, s.animation.frame_end = 1, 40
    yield from ui.press(TRANSFER)
    check(operators.state.reading is not None and operators.state.reading_for == operators.READ_TO_TRANSFER,
          f"Transfer did not read the animation first: {operators.message()}")
    check((yield from wait_for(lambda: operators.message()[1] == "wrote 40 shape keys to 'Soldier'", 60)),
          f"after reading the animation: {operators.message()}")
    ui.key("Z", ctrl=True)
    yield 0.5
    keys = bpy.data.objects["Soldier"].data.shape_keys.key_blocks
    check(not [k for k in keys if k.name.startswith("autodt Mannequin")], "Ctrl-Z left the transferred keys")
    s = settings()
    s.animation.use_scene_range = True

    # On a Copy: one copy, a second Transfer replaces its result, Remove deletes it (one undo step).
    s.result_mode = "COPY"
    soldiers = lambda: sorted(o.name for o in bpy.data.objects if o.name.startswith("Soldier") and o.type == "MESH")
    yield from transfer()
    check(soldiers() == ["Soldier", "Soldier (autodt)"], f"after Transfer On a Copy: {soldiers()}")
    copy = bpy.data.objects["Soldier (autodt)"]
    keys = len(copy.data.shape_keys.key_blocks)
    yield from transfer()
    check(soldiers() == ["Soldier", "Soldier (autodt)"], f"a second Transfer made another copy: {soldiers()}")
    check(len(bpy.data.objects["Soldier (autodt)"].data.shape_keys.key_blocks) == keys, "the result was not replaced")
    yield 0.3
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("36_results_copy.png")
    ui.scroll_sidebar(-20)
    yield 0.3
    yield from ui.press(REMOVE)
    check(soldiers() == ["Soldier"], f"Remove left the copy: {soldiers()} {operators.message()}")
    check(operators.message()[1] == "deleted the copy 'Soldier (autodt)' with its result", f"{operators.message()}")
    ui.key("Z", ctrl=True)
    yield 0.5
    check(soldiers() == ["Soldier", "Soldier (autodt)"], f"Ctrl-Z did not bring the copy back: {soldiers()}")
    s = settings()
    s.keep_copies = True
    yield from transfer()
    check(soldiers() == ["Soldier", "Soldier (autodt)", "Soldier (autodt).001"], f"keeping both: {soldiers()}")
    s.result_mode, s.keep_copies = "TARGET", False

    # A Soldier with its own rig: the shape keys are moved again; a point cache after the rig is not.
    give_own_rig(bpy.data.objects["Soldier"])
    soldier = bpy.data.objects["Soldier"]
    yield 0.5
    ui.scroll_sidebar(20)
    yield 0.5
    screenshot("37_results_own_rig.png")
    yield from transfer()
    bpy.context.scene.frame_set(20)
    key = soldier.data.shape_keys.key_blocks[scene_io.result_key_name("Mannequin", 20)]
    wanted = list(scene_io.coordinates(key.data))
    moved = largest_difference(evaluated(soldier), wanted)
    check(moved > 0.25, f"the armature moved the shape-key result by only {moved:.3f}")
    yield from ui.press(POINT_CACHE)
    yield from transfer()
    bpy.context.scene.frame_set(20)
    off = largest_difference(evaluated(soldier), wanted)
    check(off < 1e-4, f"the point cache after the armature is {off:.5f} off the result")
    yield from ui.press(REMOVE)
    s.output_kind = "SHAPE_KEYS"
    yield from transfer()
    yield from ui.press(MUTE)
    bpy.context.scene.frame_set(20)
    off = largest_difference(evaluated(soldier), wanted)
    check(off < 1e-4 and not soldier.modifiers["Armature"].show_viewport, f"muted: {off:.5f} off the result")
    print(f"own rig: the shape-key result moved {moved:.3f} again; point cache and mute: within 1e-4", flush=True)
    yield 0.5
    screenshot("38_results_muted.png")


ui.run(steps)
