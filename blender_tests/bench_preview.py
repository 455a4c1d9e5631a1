"""Frames per second of the live preview while the animation plays in a real window (run by
scripts/bench-preview.sh under xvfb-run): the sample scene at --detail 4 (an 8258-vertex Tube's crawl
onto a 3890-vertex Bar), its model found in the models folder, the animation played with Space for
PLAY_S seconds without and then with the preview. Prints one table.

    blender --factory-startup --enable-event-simulate --python blender_tests/bench_preview.py -- SCENE MODELS"""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402
import ui_driver as ui  # noqa: E402

import bpy  # noqa: E402

PLAY_S = 10.0
scene_path, models = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.open_mainfile(filepath=scene_path)
helpers.enable_addon()
from autodt_blender import operators  # noqa: E402


def frames_played(seconds):
    """Plays for `seconds` with Space; returns the frames the scene advanced through per second."""
    counted = []

    def count(scene, depsgraph=None):
        counted.append(time.monotonic())
    bpy.app.handlers.frame_change_post.append(count)
    ui.key("SPACE")
    yield seconds
    ui.key("SPACE")
    bpy.app.handlers.frame_change_post.remove(count)
    span = counted[-1] - counted[0] if len(counted) > 1 else seconds
    yield (len(counted) - 1) / span if span > 0 else 0.0


def steps():
    s = bpy.context.scene.autodt
    s.source.kind, s.source.object = "SHAPE_KEYS", bpy.data.objects["Tube"]
    s.target.kind, s.target.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
    s.animation.kind, s.animation.object = "ANIMATION", bpy.data.objects["Tube"]
    s.preset, s.hyper, s.models_dir = "tiny", helpers.TRAIN_OVERRIDES, models
    ui.check(operators.refresh_model(bpy.context.scene), f"no trained model for the scene in {models}")
    bpy.context.scene.render.fps = 24
    bpy.context.scene.sync_mode = "NONE"  # play every frame, as fast as it can (at most the scene's fps)
    yield from ui.open_sidebar_tab()
    results = []
    for preview in (False, True):
        s.live_preview = preview
        operators.state.preview_seconds.clear()
        bpy.context.scene.frame_set(1)
        yield 0.5
        run = frames_played(PLAY_S)
        yield next(run)
        fps = next(run)
        handler = operators.state.preview_seconds
        ms = {step: 1000 * sum(steps.get(step, 0.0) for _, _, steps in handler) / len(handler) if handler else 0.0
              for step in ("read", "transfer", "show")}
        ms["handler"] = 1000 * sum(t for _, t, _ in handler) / len(handler) if handler else 0.0
        results.append((preview, fps, len(handler), ms))
    ui.screenshot("bench_preview.png", crop=None)
    tube, bar = bpy.data.objects["Tube"], bpy.data.objects["Bar"]
    print(f"\nlive preview, {len(tube.data.vertices)}-vertex Tube -> {len(bar.data.vertices)}-vertex Bar, "
          f"scene at 24 fps, {PLAY_S:.0f} s of playback each, window {bpy.context.window.width}x"
          f"{bpy.context.window.height} under Xvfb")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("handler: the frame-change handler (read: the animation's shape at this frame; transfer; show: the "
          "result written into the preview key); frame: 1000 / fps; rest: the frame less the handler (Blender "
          "evaluating and redrawing)")
    print(f"{'preview':<8} {'fps':>5} {'frames':>6} {'handler ms':>10} {'read':>6} {'transfer':>8} {'show':>6} "
          f"{'frame ms':>8} {'rest ms':>7}")
    for preview, fps, count, ms in results:
        frame = 1000 / fps if fps else 0.0
        print(f"{'on' if preview else 'off':<8} {fps:5.1f} {count:6d} {ms['handler']:10.1f} {ms['read']:6.1f} "
              f"{ms['transfer']:8.1f} {ms['show']:6.1f} {frame:8.1f} {frame - ms['handler']:7.1f}")
    sys.stdout.flush()


ui.run(steps)
