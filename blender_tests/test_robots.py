"""scripts/make_robot_pair.py on the rigged robots of ../shared/data/rigged (skipped with a message when
that folder is absent): a small pair (2 training poses a side, 2 test poses each way) has one vertex count and
one connectivity per set, characters of many parts, and poses (inputs and truth) that differ from the
rest; run again it is kept as up to date. The robots sample scene (make_sample_scenes.py --robots, 2
example poses) holds the sets the add-on reads: Xbot's shape keys and dance, Ybot's shape keys, and the
hidden truth, which at a test frame is the pair's truth of that frame."""

import json
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

DATA = os.path.join(helpers.ROOT, "..", "shared", "data", "rigged")
SCRIPT = os.path.join(helpers.ROOT, "scripts", "make_robot_pair.py")
HAS_DATA = all(os.path.isfile(os.path.join(DATA, f"{n}.glb")) for n in ("Xbot", "Ybot"))
if not HAS_DATA:
    print(f"SKIP test_robots: needs {DATA}/Xbot.glb and Ybot.glb (../shared/data is absent)")


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                verts.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith("f "):
                faces.append(tuple(int(x.split("/")[0]) - 1 for x in line.split()[1:]))
    return verts, faces


def parts(folder):
    """The part count `autodt info` finds in a set (the library's own count, not this test's)."""
    out = subprocess.run([os.path.join(helpers.BUILD, "bin", "autodt"), "info", folder, "--json"],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)["parts"]


def max_distance(a, b):
    return max(max(abs(p[k] - q[k]) for k in range(3)) for p, q in zip(a, b))


def make(output):
    return subprocess.run([helpers.BLENDER, "--background", "--factory-startup", "--python-exit-code", "1",
                           "--python", SCRIPT, "--", "--data", DATA, "--output", output, "--frames", "2",
                           "--tests", "2"], capture_output=True, text=True, timeout=300)


_pair = []


def pair():
    """The small pair's folder (made once)."""
    if not _pair:
        out = os.path.join(helpers.temp_dir(), "robots")
        run = make(out)
        if run.returncode != 0:
            raise AssertionError(f"make_robot_pair.py failed:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}")
        _pair.append(out)
    return _pair[0]


@unittest.skipUnless(HAS_DATA, "needs ../shared/data/rigged")
class RobotPair(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = pair()
        cls.sets = {}
        for folder in ("source_train", "target_train", "source_test", "target_truth", "target_test",
                       "source_truth"):
            names = sorted(os.listdir(os.path.join(cls.out, folder)))
            cls.sets[folder] = {n: read_obj(os.path.join(cls.out, folder, n)) for n in names}

    def test_counts(self):
        self.assertEqual(sorted(self.sets["source_train"]), ["000.obj", "001.obj", "002.obj"])
        self.assertEqual(sorted(self.sets["target_train"]), ["000.obj", "001.obj", "002.obj"])
        self.assertEqual(sorted(self.sets["source_test"]), ["000.obj", "001.obj"])
        self.assertEqual(sorted(self.sets["target_truth"]), ["000.obj", "001.obj"])
        self.assertEqual(sorted(self.sets["target_test"]), ["000.obj", "001.obj"])
        self.assertEqual(sorted(self.sets["source_truth"]), ["000.obj", "001.obj"])
        # Xbot: Beta_Surface 14294 + Beta_Joints 10514; Ybot: Alpha_Surface 21090 + Alpha_Joints 10514
        # (after merge_vertices).
        for folder, count in (("source_train", 24808), ("source_test", 24808), ("source_truth", 24808),
                              ("target_train", 31604), ("target_truth", 31604), ("target_test", 31604)):
            for name, (verts, faces) in self.sets[folder].items():
                self.assertEqual(len(verts), count, f"{folder}/{name}")

    def test_one_connectivity_per_character(self):
        for character in (("source_train", "source_test", "source_truth"),
                          ("target_train", "target_truth", "target_test")):
            meshes = [m for folder in character for m in self.sets[folder].values()]
            for verts, faces in meshes[1:]:
                self.assertEqual(faces, meshes[0][1])

    def test_many_parts(self):
        for folder in ("source_train", "target_train"):
            verts, faces = self.sets[folder]["000.obj"]
            self.assertGreater(parts(os.path.join(self.out, folder)), 50, folder)
            self.assertTrue(all(len(f) == 3 for f in faces))

    def test_poses_differ_from_rest(self):
        for folder, rest in (("source_train", "source_train"), ("source_test", "source_train"),
                             ("source_truth", "source_train"), ("target_train", "target_train"),
                             ("target_truth", "target_train"), ("target_test", "target_train")):
            rest_verts = self.sets[rest]["000.obj"][0]
            for name, (verts, _) in self.sets[folder].items():
                if folder == rest and name == "000.obj":
                    continue
                self.assertGreater(max_distance(verts, rest_verts), 0.05, f"{folder}/{name}")

    def test_truth_follows_the_input(self):
        # Same joint motion: the truth's body (its mean vertex) travels as the input's, scaled by the
        # builds' hip heights (0.951 / 0.994), to within 10 cm (the builds spread their vertices
        # differently over the body).
        def centre(verts):
            return [sum(v[k] for v in verts) / len(verts) for k in range(3)]
        source_rest = centre(self.sets["source_train"]["000.obj"][0])
        target_rest = centre(self.sets["target_train"]["000.obj"][0])
        for name in self.sets["source_test"]:
            s = centre(self.sets["source_test"][name][0])
            t = centre(self.sets["target_truth"][name][0])
            for k in (0, 2):  # the horizontal axes (Y is up)
                self.assertAlmostEqual(t[k] - target_rest[k], 0.957 * (s[k] - source_rest[k]), delta=0.1)
            s = centre(self.sets["source_truth"][name][0])
            t = centre(self.sets["target_test"][name][0])
            for k in (0, 2):  # the horizontal axes (Y is up)
                self.assertAlmostEqual(t[k] - target_rest[k], 0.957 * (s[k] - source_rest[k]), delta=0.1)

    def test_kept_when_up_to_date(self):
        run = make(self.out)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertIn("is up to date", run.stdout)


@unittest.skipUnless(HAS_DATA, "needs ../shared/data/rigged")
class RobotScene(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        folder = helpers.temp_dir()
        run = subprocess.run([helpers.BLENDER, "--background", "--factory-startup", "--python-exit-code", "1",
                              "--python", helpers.SCENE_SCRIPT, "--", "--output", folder, "--robots", "--poses", "2"],
                             capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            raise AssertionError(f"make_sample_scenes.py --robots failed:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}")
        bpy.ops.wm.open_mainfile(filepath=os.path.join(folder, "robots.blend"))
        sys.path.insert(0, os.path.join(helpers.ROOT, "addon"))
        from autodt_blender import scene_io
        cls.scene_io = scene_io

    def spec(self, kind, name, frames=None):
        import types
        first, last = frames or (0, 0)
        return types.SimpleNamespace(kind=kind, object=bpy.data.objects[name], use_scene_range=frames is None,
                                     frame_start=first, frame_end=last, frame_step=1)

    def test_sets(self):
        read = self.scene_io.read_set
        context = bpy.context
        source = read(self.spec("SHAPE_KEYS", "Xbot"), "source", context)
        target = read(self.spec("SHAPE_KEYS", "Ybot"), "target", context)
        self.assertEqual((len(source.shapes), len(source.shapes[0]) // 3), (3, 24808))
        self.assertEqual((len(target.shapes), len(target.shapes[0]) // 3), (3, 31604))
        self.assertEqual((context.scene.frame_start, context.scene.frame_end), (1, 334))
        dance = read(self.spec("ANIMATION", "Xbot", (100, 101)), "animation", context)
        truth = read(self.spec("ANIMATION", "Ybot truth", (100, 101)), "truth", context)
        self.assertEqual(len(dance.shapes[0]) // 3, 24808)
        self.assertEqual(len(truth.shapes[0]) // 3, 31604)
        self.assertTrue(bpy.data.objects["Ybot truth"].hide_get())
        # The dance moves, and Ybot's example poses differ from its rest.
        self.assertGreater(max(abs(a - b) for a, b in zip(dance.shapes[0], dance.shapes[1])), 1e-3)
        self.assertGreater(max(abs(a - b) for a, b in zip(target.shapes[0], target.shapes[1])), 0.05)

    def test_truth_is_the_pairs(self):
        # The pair's first test pose is frame 268 of the dance; the scene's truth stands 3 m along +X
        # of the pair's frame (Xbot at the origin, Ybot at 1.5, the truth at 3), and the scene is Z up
        # where the OBJ files are Y up.
        truth = self.scene_io.read_set(self.spec("ANIMATION", "Ybot truth", (268, 268)), "truth", bpy.context)
        m = bpy.data.objects["Ybot truth"].matrix_world
        expected, _ = read_obj(os.path.join(pair(), "target_truth", "000.obj"))
        co = truth.shapes[0]
        worst = 0.0
        for i, e in enumerate(expected):
            w = m @ Vector(co[3 * i:3 * i + 3])
            worst = max(worst, abs(w.x - 3.0 - e[0]), abs(w.z - e[1]), abs(-w.y - e[2]))
        self.assertLess(worst, 1e-4)


if __name__ == "__main__":
    helpers.run(RobotPair, RobotScene)
