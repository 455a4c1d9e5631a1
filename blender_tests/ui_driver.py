"""Driving a real Blender window (under xvfb-run, with --enable-event-simulate) from a test script:
a generator of steps run by a timer (each yields the seconds to wait), simulated key and mouse events,
buttons found and pressed as a person does (press), and screenshots, whole or cropped to a region,
under build/blender_tests/shots.

Timers run outside the script, so a failure there ends Blender with os._exit(1)."""

import array
import os
import sys
import time
import traceback

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

SHOTS = os.path.join(helpers.BUILD, "blender_tests", "shots")
os.makedirs(SHOTS, exist_ok=True)


def window():
    return bpy.context.window_manager.windows[0]


def view3d():
    """(area, window region, sidebar region) of the first 3D viewport."""
    area = next(a for a in window().screen.areas if a.type == "VIEW_3D")
    return (area, next(r for r in area.regions if r.type == "WINDOW"),
            next(r for r in area.regions if r.type == "UI"))


def override(**extra):
    area, region, _ = view3d()
    return dict(window=window(), screen=window().screen, area=area, region=region, **extra)


def sidebar_override():
    area, _, sidebar = view3d()
    return dict(window=window(), screen=window().screen, area=area, region=sidebar)


def move(x, y):
    """Moves the pointer to (x, y). Twice: the first move out of a button only lets go of it, and the
    button under the pointer takes the keys and clicks that follow only after another move (measured
    on 3.4: a Ctrl+C after one move from a property button onto an operator button copied the
    property)."""
    for _ in range(2):
        window().event_simulate(type="MOUSEMOVE", value="NOTHING", x=int(x), y=int(y))


def click(x, y):
    """Generator: moves the pointer to (x, y), coming from the status bar, then presses and releases
    the left button there; returns the time.monotonic() of the press. (A button the pointer has
    rested on for a while, or just pressed, ignored a press until the pointer had left it: measured in
    Blender 3.4 under Xvfb. The status bar, unlike the viewport, costs nothing to redraw.)"""
    move(window().width // 2, _unit() // 2)
    yield 0.0
    move(x, y)
    yield 0.0
    window().event_simulate(type="LEFTMOUSE", value="PRESS", x=int(x), y=int(y))
    window().event_simulate(type="LEFTMOUSE", value="RELEASE", x=int(x), y=int(y))
    pressed = time.monotonic()
    yield 0.3
    return pressed


#: Where each sidebar button was last found: what Ctrl+C copies over it -> (x, y).
_found = {}


def _unit():
    return int(20 * bpy.context.preferences.system.ui_scale)


def _copied_at(x, y, is_property):
    """Generator: what Blender copies with the pointer at (x, y) (returned; "" for nothing): Ctrl+C
    over an operator button copies its command ("bpy.ops.autodt.train()"), Ctrl+Shift+Alt+C over a
    property button its full path ('bpy.data.scenes["Scene"].autodt.live_preview'). A disabled button
    copies nothing."""
    wm = bpy.context.window_manager
    wm.clipboard = ""
    move(x, y)
    for value in ("PRESS", "RELEASE"):
        window().event_simulate(type="C", value=value, ctrl=True, shift=is_property, alt=is_property, x=x, y=y)
    yield 0.0
    copied = wm.clipboard
    if copied.startswith("bpy."):
        _found[copied] = (x, y)
    return copied


def find_button(copied, near=None):
    """Generator: window coordinates of a point on the enabled sidebar button over which Blender
    copies `copied` (see _copied_at), found with the pointer as a person would find it: the pointer
    moved over the sidebar row by row, a copy shortcut pressed at each point. Where the button was
    found before, its column is searched first, nearest rows first (the layout moves up and down as
    messages come and go); otherwise every row from the top, at three points (the left and right half,
    the icon at the row's end); not found, the sidebar is scrolled on. A point found is looked at again
    a moment later: when a panel changes height Blender slides the panels below to their new place over
    several redraws. `near`: what another button copies, where this one is looked for first when it
    was not found before (Cancel takes Train's place). Use: x, y = yield from ui.find_button(...)."""
    if near in _found and copied not in _found:
        _found[copied] = _found[near]
    for _ in range(6):
        found = yield from _search(copied)
        if found is None:  # below the sidebar's end, perhaps: scroll on
            scroll_sidebar(4)
            yield 0.3
            continue
        yield 0.3
        if (yield from _copied_at(*found, not copied.startswith("bpy.ops."))) == copied:
            return found
    raise AssertionError(f"no enabled button for {copied} in the sidebar (disabled, or it keeps moving)")


def _search(copied):
    is_property = not copied.startswith("bpy.ops.")
    _, _, sidebar = view3d()
    unit = _unit()
    rows = range(sidebar.y + sidebar.height - unit // 2, sidebar.y, -(unit * 9 // 10))  # every button meets one
    content = sidebar.width - int(1.3 * unit)  # the tabs take the region's right edge
    columns = (sidebar.x + int(0.3 * content), sidebar.x + int(0.7 * content), sidebar.x + content - int(1.3 * unit))
    points = [(x, y) for y in rows for x in columns]
    if copied in _found:
        x, last = _found[copied]
        points = sorted(((x, y) for y in rows if abs(y - last) <= 10 * unit), key=lambda p: abs(p[1] - last)) + points
    for x, y in points:
        if (yield from _copied_at(x, y, is_property)) == copied:
            return x, y
    return None


def press(copied, near=None):
    """Generator: finds the sidebar button for `copied` (see find_button) and clicks it."""
    x, y = yield from find_button(copied, near)
    print(f"press {copied} at ({x}, {y})", flush=True)
    yield from click(x, y)


def key(type, ctrl=False, shift=False, alt=False, over="viewport"):
    """Presses and releases a key with the mouse over the viewport (or the sidebar)."""
    area, region, sidebar = view3d()
    r = sidebar if over == "sidebar" else region
    x, y = r.x + r.width // 2, r.y + r.height // 2
    move(x, y)
    for value in ("PRESS", "RELEASE"):
        window().event_simulate(type=type, value=value, ctrl=ctrl, shift=shift, alt=alt, x=x, y=y)


def scroll_sidebar(steps):
    """Turns the mouse wheel over the sidebar: positive steps scroll down."""
    _, _, sidebar = view3d()
    x, y = sidebar.x + sidebar.width // 2, sidebar.y + sidebar.height // 2
    move(x, y)
    for _ in range(abs(steps)):
        window().event_simulate(type="WHEELDOWNMOUSE" if steps > 0 else "WHEELUPMOUSE", value="PRESS", x=x, y=y)


def _window_pixels():
    """(width, height, array('f') RGBA from the bottom row up) of a screenshot of the window now."""
    path = os.path.join(SHOTS, "probe.tmp.png")
    with bpy.context.temp_override(**override()):
        bpy.ops.screen.screenshot(filepath=path)
    image = bpy.data.images.load(path)
    try:
        width, height = image.size
        pixels = array.array("f", [0.0]) * (width * height * 4)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
        os.remove(path)
    return width, height, pixels


def last_panel_header():
    """Window coordinates of the middle of the sidebar's lowest panel header, found on a screenshot:
    the sidebar's panels are opaque over the viewport, so the lowest row of panel colour (below the
    first panel's) is the bottom of the panels, and the header sits just above it."""
    _, _, sidebar = view3d()
    width, _, pixels = _window_pixels()
    x = sidebar.x + 24

    def colour(y):
        i = (y * width + x) * 4
        return pixels[i:i + 3]
    panel = colour(sidebar.y + sidebar.height - 40)  # beside the AutoDT header's content, panel colour

    def is_panel(y):
        return max(abs(a - b) for a, b in zip(colour(y), panel)) < 0.004
    for y in range(sidebar.y + 2, sidebar.y + sidebar.height - 8):
        if all(is_panel(y + k) for k in range(8)):  # eight rows: not a grid line of the viewport
            return sidebar.x + sidebar.width // 2, y + int(14 * bpy.context.preferences.system.ui_scale)
    raise AssertionError("no panel found in the sidebar")


def bottom_of_sidebar():
    """Window coordinates of the middle of the sidebar's lowest row: a panel header there when the
    sidebar is scrolled to its end and its panels are taller than it."""
    _, _, sidebar = view3d()
    return sidebar.x + sidebar.width // 2, sidebar.y + int(12 * bpy.context.preferences.system.ui_scale)


def open_sidebar_tab():
    """Opens the sidebar and clicks its third tab (Tool, View, AutoDT) where factory settings draw it."""
    area, _, _ = view3d()
    area.spaces[0].show_region_ui = True
    yield 0.5
    _, _, sidebar = view3d()
    yield from click(sidebar.x + sidebar.width - 9, sidebar.y + sidebar.height - 121)


def screenshot(name, crop="sidebar"):
    """Saves the window as SHOTS/name; crop="sidebar" keeps only the sidebar, "statusbar" the bottom
    bar, None the whole window. Returns the path."""
    path = os.path.join(SHOTS, name)
    full = path if crop is None else path + ".full.png"
    with bpy.context.temp_override(**override()):
        bpy.ops.screen.screenshot(filepath=full)
    if crop is not None:
        _, _, sidebar = view3d()
        if crop == "sidebar":
            box = (sidebar.x, sidebar.y, sidebar.width, sidebar.height)
        else:  # the status bar is a global area, not among the screen's: the window's bottom strip
            height = int(26 * bpy.context.preferences.system.ui_scale)
            box = (0, 0, window().width, height)
        _crop(full, path, *box)
        os.remove(full)
    print(f"screenshot {path}", flush=True)
    return path


def _crop(source, path, x, y, w, h):
    image = bpy.data.images.load(source)
    try:
        width, height = image.size
        pixels = array.array("f", [0.0]) * (width * height * 4)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    x, y = max(0, x), max(0, y)
    w, h = min(w, width - x), min(h, height - y)
    out = array.array("f")
    for row in range(y, y + h):
        start = (row * width + x) * 4
        out.extend(pixels[start:start + w * 4])
    image = bpy.data.images.new("crop", w, h, alpha=True)
    try:
        image.pixels.foreach_set(out)
        image.filepath_raw = path
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)


def info_log():
    """Generator: switches an area to the Info editor for a moment (it fills on draw) and yields the
    reports' text as its last value (use: `log = yield from ui.info_log()`)."""
    area = next(a for a in window().screen.areas if a.type not in ("VIEW_3D", "STATUSBAR", "TOPBAR"))
    old = area.type
    area.type = "INFO"
    try:
        yield 0.5
        region = next(r for r in area.regions if r.type == "WINDOW")
        with bpy.context.temp_override(window=window(), screen=window().screen, area=area, region=region):
            bpy.ops.info.select_all(action="SELECT")
            bpy.ops.info.report_copy()
        screenshot("info_log.png", crop=None)
        return bpy.context.window_manager.clipboard
    finally:
        area.type = old


def check(condition, text):
    if not condition:
        raise AssertionError(text)


def cancel_transfer(run, x, y, result_unchanged):
    """Generator: clicks Cancel Transfer at (x, y); checks that the transfer `run` stopped within a
    second, its worker and folder gone, no half-written object left and result_unchanged() true;
    returns the message shown."""
    from autodt_blender import operators
    pressed = yield from click(x, y)
    check((yield from wait_for(lambda: operators.state.transfer is None, 5, 0.02)), "Cancel did not stop the transfer")
    took = time.monotonic() - pressed
    check(run.phase == "cancelled", f"transfer after Cancel: {run.phase} {run.error}")
    check(run.job.process is None or run.job.process.poll() is not None, "the transfer worker runs on after Cancel")
    check(not os.path.exists(run.job.folder), "the transfer folder stayed")
    check(not [o for o in bpy.data.objects if o.name.endswith("(autodt writing)")], "the writing object stayed")
    check(result_unchanged(), "Cancel left the result object changed")
    text = operators.message()[1]
    print(f"cancel: stopped {took:.2f} s after the click: {text}", flush=True)
    check(took < 1.0, f"Cancel took {took:.2f} s")
    return text


def settings():
    """The add-on's settings of the scene."""
    return bpy.context.scene.autodt


def wait_for(condition, seconds, interval=0.1):
    """A step generator (yield from it): waits up to `seconds`, checking every `interval`; returns
    whether the condition came true."""
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        yield interval
    return condition()


#: Seconds and processor seconds the test's own steps have taken on the main thread so far
#: (MainThreadGaps leaves them out).
_steps_seconds = [0.0, 0.0]


class MainThreadGaps:
    """How long Blender's main thread was held (by the add-on, its drawing, Blender itself) while
    measuring: a timer every `interval` seconds notes how late it runs, and how much processor time
    the main thread used meanwhile (on a loaded machine a hold is longer than the work in it: the
    thread waits for a core). The time the test's own steps take (screenshots, button searches) is
    left out. `longest` / `longest_cpu`: the longest hold in seconds and the most processor time in
    one; `holds`: every hold over 0.1 s as (seconds, processor seconds, seconds after start()). A hold
    is counted when the timer runs after it: yield a moment (settled) before reading them, or a hold
    that ended just before (the step itself may run first) is missed."""

    def __init__(self, interval=0.02):
        self.interval = interval
        self.longest = self.longest_cpu = 0.0
        self.holds = []
        self._last = None
        # One bound method for register and unregister: each self._tick is a new object, which
        # bpy.app.timers.is_registered does not know.
        self._timer = self._tick

    def start(self):
        self.longest = self.longest_cpu = 0.0
        self.holds = []
        self._started = time.monotonic()
        self._last = (self._started, time.thread_time(), _steps_seconds[0], _steps_seconds[1])
        if not bpy.app.timers.is_registered(self._timer):
            bpy.app.timers.register(self._timer, first_interval=self.interval, persistent=True)

    def settled(self):
        """Generator: yields until the timer has run once more (a hold that just ended is counted)."""
        last = self._last
        while self._last is last:
            yield self.interval

    def stop(self):
        if bpy.app.timers.is_registered(self._timer):
            bpy.app.timers.unregister(self._timer)
        self._last = None

    def _tick(self):
        now, cpu, steps, steps_cpu = time.monotonic(), time.thread_time(), _steps_seconds[0], _steps_seconds[1]
        if self._last is not None:
            gap = now - self._last[0] - (steps - self._last[2]) - self.interval
            used = cpu - self._last[1] - (steps_cpu - self._last[3])
            if gap > 0.1:
                self.holds.append((round(gap, 3), round(used, 3), round(now - self._started, 1)))
            self.longest = max(self.longest, gap)
            self.longest_cpu = max(self.longest_cpu, used)
        self._last = (now, cpu, steps, steps_cpu)
        return self.interval


def run(steps, timeout_s=900):
    """Runs the generator `steps` from a timer; quits Blender when it ends, exit 1 when it raises."""
    started = time.monotonic()
    iterator = steps()

    def driver():
        step_started, step_cpu = time.monotonic(), time.thread_time()
        try:
            if time.monotonic() - started > timeout_s:
                raise AssertionError(f"UI test still running after {timeout_s} s")
            return next(iterator)
        except StopIteration:
            print("UI test: ok", flush=True)
            bpy.ops.wm.quit_blender()
            return None
        except Exception:  # noqa: B902 - any failure must reach the exit code
            traceback.print_exc()
            sys.stdout.flush()
            os._exit(1)
        finally:
            _steps_seconds[0] += time.monotonic() - step_started
            _steps_seconds[1] += time.thread_time() - step_cpu

    bpy.app.timers.register(driver, first_interval=1.0, persistent=True)  # survives opening a file
