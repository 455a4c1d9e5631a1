"""Shared by the Blender tests: enabling the add-on from the build tree, making scenes, and running a
test module so that a failure reaches Blender's exit code (with --python-exit-code 1, an uncaught
exception does; unittest.main(exit=False) alone would not)."""

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import addon_utils
import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.environ.get("AUTODT_BUILD_DIR", os.path.join(ROOT, "build"))
ADDON_DIR = os.path.join(BUILD, "addon")
SCENE_SCRIPT = os.path.join(ROOT, "scripts", "make_sample_scenes.py")
BATCH_SCRIPT = os.path.join(ROOT, "scripts", "batch_transfer.py")
BLENDER = bpy.app.binary_path
#: The tests' sample scene has fewer example poses than the real one, and training runs with tiny
#: iteration counts (TRAIN_OVERRIDES), so that the suite stays quick.
POSES = 12
SHAPES = POSES + 1  # the poses and the rest shape ("Basis")
FRAMES = 48
TRAIN_OVERRIDES = "vae.iterations=30 simnet.iterations=20 simnet.iterations2=10 gan.iterations=10"


def enable_addon():
    if ADDON_DIR not in sys.path:
        sys.path.insert(0, ADDON_DIR)
    module = addon_utils.enable("autodt_blender", default_set=True, handle_error=None)
    if module is None:
        raise RuntimeError(f"cannot enable the add-on from {ADDON_DIR}")
    return module


def disable_addon():
    addon_utils.disable("autodt_blender", default_set=True)


def sample_scene_path():
    """The tests' sample scene in the build tree (the script keeps it when it is up to date)."""
    folder = os.path.join(BUILD, "blender_tests", "scenes")
    path = os.path.join(folder, "tube_to_bar.blend")
    subprocess.run([BLENDER, "--background", "--factory-startup", "--python-exit-code", "1",
                    "--python", SCENE_SCRIPT, "--", "--output", folder, "--poses", str(POSES)],
                   check=True, stdout=subprocess.DEVNULL)
    return path


#: The rigged robots (Xbot.glb, Ybot.glb) the robots scene is made from; absent on machines without
#: the shared data, where the tests that need them skip.
RIGGED_DATA = os.path.join(ROOT, "..", "shared", "data", "rigged")


def robots_scene_path():
    """The robots sample scene (scripts/make_sample_scenes.py --robots, 2 example poses each) in the
    build tree, made when missing or out of date; None when ../shared/data/rigged is absent."""
    if not os.path.isfile(os.path.join(RIGGED_DATA, "Xbot.glb")):
        return None
    folder = os.path.join(BUILD, "blender_tests", "scenes", "robots")
    subprocess.run([BLENDER, "--background", "--factory-startup", "--python-exit-code", "1",
                    "--python", SCENE_SCRIPT, "--", "--output", folder, "--robots", "--poses", "2"],
                   check=True, stdout=subprocess.DEVNULL)
    return os.path.join(folder, "robots.blend")


def open_sample_scene():
    bpy.ops.wm.open_mainfile(filepath=sample_scene_path())


def new_scene():
    """An empty scene (the add-on stays enabled: read_homefile keeps the preferences)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    if not hasattr(bpy.types.Scene, "autodt"):
        enable_addon()


def mesh_object(name, verts, faces, location=(0, 0, 0)):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    bpy.context.scene.collection.objects.link(obj)
    return obj


def grid(n=3, scale=1.0, lift=0.0):
    """A closed box-like mesh: an n by n grid folded into a tetrahedron is overkill; a cube of quads is
    enough for the set readers (8 vertices, 6 quads)."""
    s = scale
    verts = [(-s, -s, -s + lift), (s, -s, -s), (s, s, -s), (-s, s, -s),
             (-s, -s, s), (s, -s, s), (s, s, s + lift), (-s, s, s)]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return verts, faces


_temp_dirs = []


def temp_dir():
    """A fresh folder, removed when Blender exits."""
    path = tempfile.mkdtemp(prefix="autodt-blender-test-")
    _temp_dirs.append(path)
    return path


@atexit.register
def _remove_temp_dirs():
    for path in _temp_dirs:
        shutil.rmtree(path, ignore_errors=True)


def run(*cases):
    """Runs the test cases; raises when any fails (the exit code then says so)."""
    suite = unittest.TestSuite()
    loader = unittest.TestLoader()
    for case in cases:
        suite.addTests(loader.loadTestsFromTestCase(case))
    result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)
    if not result.wasSuccessful():
        raise SystemExit(1)
