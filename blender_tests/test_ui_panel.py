"""The panel in a real Blender window (run under xvfb-run by run.sh, with --enable-event-simulate):
the sidebar tab, Train through the background worker with progress arriving in timer callbacks,
Cancel within two seconds, training to the end, Transfer. Screenshots of each state go to
build/blender_tests/ui/ for a person to look at.

Timers run outside the script, so a failure there ends Blender with os._exit(1)."""

import os
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402

SHOTS = os.path.join(helpers.BUILD, "blender_tests", "ui")
TIMEOUT_S = 600
os.makedirs(SHOTS, exist_ok=True)

helpers.open_sample_scene()
helpers.enable_addon()
from autodt_blender import operators  # noqa: E402

settings = bpy.context.scene.autodt
settings.source.kind, settings.source.object = "SHAPE_KEYS", bpy.data.objects["Tube"]
settings.target.kind, settings.target.object = "SHAPE_KEYS", bpy.data.objects["Bar"]
settings.animation.kind, settings.animation.object = "ANIMATION", bpy.data.objects["Tube"]
settings.preset = "tiny"
settings.hyper = "vae.iterations=100000"  # the first run is cancelled
settings.models_dir = helpers.temp_dir()
started = time.monotonic()


def window_override():
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return dict(window=window, screen=window.screen, area=area, region=region), area


def screenshot(name):
    override, _ = window_override()
    path = os.path.join(SHOTS, name)
    with bpy.context.temp_override(**override):
        bpy.ops.screen.screenshot(filepath=path)
    print(f"screenshot {path}", flush=True)


def check(condition, text):
    if not condition:
        raise AssertionError(text)


def steps():
    override, area = window_override()
    area.spaces[0].show_region_ui = True
    yield 0.5
    # Click the sidebar's third tab (Tool, View, AutoDT): where factory settings draw it.
    sidebar = next(r for r in area.regions if r.type == "UI")
    x, y = sidebar.x + sidebar.width - 9, sidebar.y + sidebar.height - 121
    window = override["window"]
    window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    yield 0.2
    window.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
    window.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
    yield 0.5
    screenshot("panel_idle.png")

    # Train, watch the progress arrive, cancel.
    with bpy.context.temp_override(**override):
        check(bpy.ops.autodt.train() == {"FINISHED"}, "Train did not start")
    job = operators.state.job
    check(job is not None, "no job after Train")
    while job.status.iteration == 0 and not job.finished:
        yield 0.1
    check(not job.finished, f"training ended before any progress: {job.status.state} {job.status.error}")
    yield 0.5
    screenshot("panel_training.png")
    check(bpy.context.window_manager.autodt.progress >= 0.0, "no progress value")
    cancel_at = time.monotonic()
    with bpy.context.temp_override(**override):
        bpy.ops.autodt.cancel()
    while operators.state.job is not None:
        yield 0.05
    took = time.monotonic() - cancel_at
    print(f"cancel took {took:.2f} s", flush=True)
    check(took < 2.5, f"cancel took {took:.1f} s")
    check(job.status.state == "cancelled", f"state after cancel: {job.status.state}")
    yield 0.3
    screenshot("panel_cancelled.png")

    # Train to the end, then transfer.
    settings.hyper = helpers.TRAIN_OVERRIDES
    with bpy.context.temp_override(**override):
        check(bpy.ops.autodt.train() == {"FINISHED"}, "Train did not start again")
    while operators.state.job is not None:
        yield 0.2
    check(settings.model_dir, f"no model after training: {operators.state.message}")
    with bpy.context.temp_override(**override):
        # undo=True: push an undo step as a click on the button does.
        check(bpy.ops.autodt.transfer("EXEC_DEFAULT", True) == {"FINISHED"},
              f"Transfer failed: {operators.state.message}")
    keys = bpy.data.objects["Bar"].data.shape_keys.key_blocks
    check(sum(k.name.startswith("autodt ") for k in keys) == helpers.FRAMES, "expected a result key per frame")
    bpy.context.scene.frame_set(20)
    yield 0.5
    screenshot("panel_transferred.png")

    # The whole transfer is one undo step.
    with bpy.context.temp_override(**override):
        bpy.ops.ed.undo()
    yield 0.3
    keys = bpy.data.objects["Bar"].data.shape_keys.key_blocks
    check(len(keys) == helpers.SHAPES, f"after one undo the Bar has {len(keys)} shape keys, not {helpers.SHAPES}")


def driver(iterator=steps()):
    try:
        if time.monotonic() - started > TIMEOUT_S:
            raise AssertionError(f"UI test still running after {TIMEOUT_S} s")
        return next(iterator)
    except StopIteration:
        print("UI test: ok", flush=True)
        bpy.ops.wm.quit_blender()
        return None
    except Exception:  # noqa: B902 - any failure must reach the exit code
        traceback.print_exc()
        sys.stdout.flush()
        os._exit(1)


bpy.app.timers.register(driver, first_interval=1.0)
