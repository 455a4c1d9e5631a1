"""The robots pair with truth, and the robots sample scene, from the two rigged robots in
../shared/data/rigged/ (Xbot.glb and Ybot.glb: one Mixamo skeleton, two builds, many parts each):

    blender --background --factory-startup --python-exit-code 1 --python scripts/make_robot_pair.py -- \
        [--data DIR] [--output DIR] [--scene FILE.blend] [--frames N] [--tests N] [--force]

Each robot's meshes (Xbot: Beta_Surface + Beta_Joints; Ybot: Alpha_Surface + Alpha_Joints) are joined
into one character of many parts (separate connected components), imported with merge_vertices.
One joint motion drives both: at a frame of one of Xbot's own dances, each bone's rotation in the world
frame of the bind pose (R_pose * R_bind^-1, so that bone rolls do not matter) is given to the
same-named bone of Ybot (both have a T bind pose and Mixamo bone names); the hips' travel is scaled by
the ratio of the hip heights. Ybot posed so is the truth of the Xbot pose, and the other way round.

--output DIR (default build/data/robots) writes OBJ folders, one connectivity each, coordinates in the
world frame with each character's bind hips above the origin, Y up (as OBJ and glTF have it; Blender's
OBJ importer turns them back to Z up), the robots facing +Z:
    source_train/   000.obj Xbot's rest (bind pose), then --frames (50) poses of Xbot's dance A
                    ("dance", frames 1-267: its first 80 %)
    target_train/   000.obj Ybot's rest, then --frames poses of Ybot driven by dance B ("dance1",
                    frames 1-248: its first 80 %) (another dance: the two sets are unpaired)
    source_test/    --tests (16) Xbot poses from dance A's held-out end (frames 268-334)
    target_truth/   Ybot posed by the same joint rotations, under the same names
    target_test/    the reverse direction (Ybot -> Xbot): --tests Ybot poses from dance B's held-out
                    end (frames 249-311)
    source_truth/   Xbot posed by the same joint rotations, under the same names
    robots.json     what was made: frames, vertex and face counts, parts, script version
Each direction's test poses come from the held-out end of its source's dance: the source set has
seen that dance's other moves, the target set only another dance.
--scene FILE.blend writes the robots sample scene:
    "Xbot"  the source: the joined Xbot mesh on its armature ("Xbot Rig") dancing dance A (frames
            1-334 of the scene), with its --frames example poses (the training poses above) as shape
            keys after "Basis" (the rest)
    "Ybot"  the target: the joined Ybot mesh with --frames poses of dance B as shape keys (the rig
            baked away), standing beside Xbot
    "Ybot truth"  hidden: Ybot's own armature-driven copy dancing the retargeted dance A, the answer
            to compare a transfer with
Without the data folder the script says so in one line and exits 0 (nothing written). A pair or
scene that exists and was made by this script's version with the same options is kept unless --force.
"""

import json
import math
import os
import sys

import bpy
from mathutils import Matrix, Vector

SCRIPT_VERSION = 3
FRAMES = 50
TESTS = 16
TRAIN_FRACTION = 0.8  # of each dance: the training poses come from its start, the tests from the rest
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHARACTERS = {"Xbot": ("Beta_Surface", "Beta_Joints"), "Ybot": ("Alpha_Surface", "Alpha_Joints")}
DANCE_A, DANCE_B = "dance", "dance1"  # Xbot's actions are these plus "_XBOT"
HIPS = "mixamorig:Hips"
#: Blender's Z-up world to the OBJ files' Y up: (x, y, z) -> (x, z, -y); the robots then face +Z.
Y_UP = Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))


def log(message):
    print(f"make_robot_pair: {message}", flush=True)


class Robot:
    """One imported robot: its armature and its joined mesh (armature-deformed)."""

    def __init__(self, name, path):
        import numpy  # the glTF importer needs it; numpy 1.24 dropped the alias it uses
        if "bool" not in numpy.__dict__:
            numpy.bool = bool
        before = set(bpy.data.objects)
        bpy.ops.import_scene.gltf(filepath=path, merge_vertices=True)
        new = [o for o in bpy.data.objects if o not in before]
        arms = [o for o in new if o.type == "ARMATURE"]
        if len(arms) != 1:
            raise RuntimeError(f"{path}: expected one armature, found {len(arms)}")
        self.name, self.arm = name, arms[0]
        self.actions = {}
        if self.arm.animation_data:
            for track in self.arm.animation_data.nla_tracks:
                for strip in track.strips:
                    self.actions[track.name] = strip.action
            if self.arm.animation_data.action:
                self.actions.setdefault(self.arm.animation_data.action.name.rsplit("_", 1)[0],
                                        self.arm.animation_data.action)
        self.arm.animation_data_clear()
        for action in self.actions.values():  # the importer keys the armature object's own (constant)
            for fc in [fc for fc in action.fcurves if not fc.data_path.startswith("pose.bones")]:
                action.fcurves.remove(fc)  # transform too: it would pin the rig where the file had it
        meshes = {o.name: o for o in new if o.type == "MESH"}
        parts = [meshes.get(n) for n in CHARACTERS[name]]
        if None in parts:
            raise RuntimeError(f"{path}: expected meshes {CHARACTERS[name]}, found {sorted(meshes)}")
        others = [o.name for o in new if o.type not in ("ARMATURE", "MESH")]
        bpy.ops.object.select_all(action="DESELECT")
        for o in parts:
            o.select_set(True)
        bpy.context.view_layer.objects.active = parts[0]
        bpy.ops.object.join()
        self.mesh = parts[0]
        self.mesh.name = self.mesh.data.name = name
        self.arm.name = self.arm.data.name = f"{name} Rig"
        for n in others:  # anything else the file held (lights, cameras, empties)
            bpy.data.objects.remove(bpy.data.objects[n])
        bpy.context.view_layer.update()
        self.bind = {b.name: self.arm.matrix_world @ b.matrix_local for b in self.arm.data.bones}
        self.hips = self.bind[HIPS].translation.copy()
        # The frame of the OBJ files: bind hips above the origin, Y up (as glTF and OBJ have it).
        self.offset = Y_UP @ Matrix.Translation((-self.hips.x, -self.hips.y, 0.0))

    def play(self, action, frame):
        """Poses the armature by one of its own actions at a frame; returns each bone's world matrix."""
        animation = self.arm.animation_data or self.arm.animation_data_create()
        animation.action = action
        bpy.context.scene.frame_set(frame)
        mw = self.arm.matrix_world
        return {pb.name: mw @ pb.matrix for pb in self.arm.pose.bones}

    def drive(self, world, source):
        """Poses the armature by the world bone matrices `world` of the robot `source`: every bone of
        the same name turns by the same rotation in the world frame of the bind pose; the hips travel
        as the source's, scaled by the ratio of the hip heights."""
        if self.arm.animation_data:
            self.arm.animation_data.action = None
        inverse = self.arm.matrix_world.inverted()
        scale = self.hips.z / source.hips.z
        posed = {}  # armature-space pose matrices of the bones done so far (parents first)
        for bone in _parents_first(self.arm.data.bones):
            pb = self.arm.pose.bones[bone.name]
            bind = self.bind[bone.name]
            if bone.name in world:
                turn = world[bone.name].to_3x3() @ source.bind[bone.name].to_3x3().inverted()
            else:
                turn = Matrix.Identity(3)
            rotation = (turn @ bind.to_3x3()).to_4x4()
            if bone.parent is None:
                if bone.name in world:
                    travel = world[bone.name].translation - source.bind[bone.name].translation
                else:
                    travel = 0 * bind.translation
                wanted = Matrix.Translation(bind.translation + scale * travel) @ rotation
                rest = bone.matrix_local
            else:
                # The bone's head where its parent's pose puts it: only its rotation is free.
                rest = posed[bone.parent.name] @ bone.parent.matrix_local.inverted() @ bone.matrix_local
                wanted = Matrix.Translation(self.arm.matrix_world @ rest.translation) @ rotation
            arm_space = inverse @ wanted
            pb.matrix_basis = rest.inverted() @ arm_space
            posed[bone.name] = arm_space

    def rest(self):
        if self.arm.animation_data:
            self.arm.animation_data.action = None
        for pb in self.arm.pose.bones:
            pb.matrix_basis = Matrix.Identity(4)

    def coordinates(self, world=True):
        """The armature-deformed vertex positions as a flat list (OBJ frame, or the mesh's own)."""
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated = self.mesh.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            co = [0.0] * (3 * len(mesh.vertices))
            mesh.vertices.foreach_get("co", co)
        finally:
            evaluated.to_mesh_clear()
        if not world:
            return co
        m = self.offset @ self.mesh.matrix_world
        import numpy
        points = numpy.array(co, dtype=numpy.float64).reshape(-1, 3)
        r = numpy.array(m.to_3x3())
        t = numpy.array(m.translation)
        return (points @ r.T + t).ravel().tolist()

    def triangles(self):
        tris = []
        for p in self.mesh.data.polygons:
            v = list(p.vertices)
            tris.extend((v[0], v[i], v[i + 1]) for i in range(1, len(v) - 1))
        return tris


def _parents_first(bones):
    order, seen = [], set()

    def visit(b):
        if b.name in seen:
            return
        if b.parent:
            visit(b.parent)
        seen.add(b.name)
        order.append(b)
    for b in bones:
        visit(b)
    return order


def components(count, triangles):
    """(number of connected components over the triangles, number of vertices in no triangle)."""
    parent = list(range(count))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a
    used = [False] * count
    for a, b, c in triangles:
        used[a] = used[b] = used[c] = True
        ra, rb, rc = find(a), find(b), find(c)
        parent[rb] = ra
        parent[find(rc)] = ra
    roots = {find(i) for i in range(count) if used[i]}
    return len(roots), used.count(False)


def write_obj(path, co, triangles):
    lines = [f"v {co[i]:.6g} {co[i + 1]:.6g} {co[i + 2]:.6g}\n" for i in range(0, len(co), 3)]
    lines += [f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in triangles]
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.writelines(lines)
    os.replace(tmp, path)


def spread(first, last, count):
    """`count` whole frames spread evenly over first..last (inclusive)."""
    if count == 1:
        return [first]
    return sorted({round(first + (last - first) * i / (count - 1)) for i in range(count)})


def plan(x, frames, tests):
    a, b = x.actions[DANCE_A], x.actions[DANCE_B]
    end_a = int(math.floor(a.frame_range[1]))
    end_b = int(math.floor(b.frame_range[1]))
    split_a, split_b = int(end_a * TRAIN_FRACTION), int(end_b * TRAIN_FRACTION)
    return {"dance_a": a.name, "dance_b": b.name,
            "source_train": spread(1, split_a, frames), "target_train": spread(1, split_b, frames),
            "test": spread(split_a + 1, end_a, tests), "reverse_test": spread(split_b + 1, end_b, tests),
            "scene_frames": [1, end_a]}


def load(data):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    robots = {name: Robot(name, os.path.join(data, f"{name}.glb")) for name in CHARACTERS}
    x = robots["Xbot"]
    for dance in (DANCE_A, DANCE_B):
        if dance not in x.actions:
            raise RuntimeError(f"Xbot.glb has no action '{dance}' (it has {sorted(x.actions)})")
    return robots


def make_pair(robots, output, frames, tests):
    x, y = robots["Xbot"], robots["Ybot"]
    p = plan(x, frames, tests)
    a, b = x.actions[DANCE_A], x.actions[DANCE_B]
    tmp = output + ".tmp"
    if os.path.exists(tmp):
        import shutil
        shutil.rmtree(tmp)
    for folder in ("source_train", "target_train", "source_test", "target_truth", "target_test", "source_truth"):
        os.makedirs(os.path.join(tmp, folder))
    tx, ty = x.triangles(), y.triangles()
    x.rest()
    y.rest()
    write_obj(os.path.join(tmp, "source_train", "000.obj"), x.coordinates(), tx)
    write_obj(os.path.join(tmp, "target_train", "000.obj"), y.coordinates(), ty)
    for i, f in enumerate(p["source_train"], 1):
        x.play(a, f)
        write_obj(os.path.join(tmp, "source_train", f"{i:03d}.obj"), x.coordinates(), tx)
    for i, f in enumerate(p["target_train"], 1):
        y.drive(x.play(b, f), x)
        write_obj(os.path.join(tmp, "target_train", f"{i:03d}.obj"), y.coordinates(), ty)
    for i, f in enumerate(p["test"]):
        world = x.play(a, f)
        y.drive(world, x)
        write_obj(os.path.join(tmp, "source_test", f"{i:03d}.obj"), x.coordinates(), tx)
        write_obj(os.path.join(tmp, "target_truth", f"{i:03d}.obj"), y.coordinates(), ty)
    for i, f in enumerate(p["reverse_test"]):
        world = x.play(b, f)
        y.drive(world, x)
        write_obj(os.path.join(tmp, "target_test", f"{i:03d}.obj"), y.coordinates(), ty)
        write_obj(os.path.join(tmp, "source_truth", f"{i:03d}.obj"), x.coordinates(), tx)
    info = {"generator": "scripts/make_robot_pair.py", "version": SCRIPT_VERSION, "frames": frames, "tests": tests,
            "rest": "000.obj", "poses": p}
    for role, r, tris in (("source", x, tx), ("target", y, ty)):
        parts, loose = components(len(r.mesh.data.vertices), tris)
        info[role] = {"name": r.name, "vertices": len(r.mesh.data.vertices), "faces": len(tris), "parts": parts,
                      "loose_vertices": loose, "hips_height": r.hips.z}
    with open(os.path.join(tmp, "robots.json"), "w") as f:
        json.dump(info, f, indent=1)
    if os.path.exists(output):
        import shutil
        shutil.rmtree(output)
    os.replace(tmp, output)
    return info


def make_scene(robots, path, frames):
    """The robots sample scene (see the module's docstring); robots are used up (posed, rigs removed)."""
    x, y = robots["Xbot"], robots["Ybot"]
    scene = bpy.context.scene
    p = plan(x, frames, 1)
    a, b = x.actions[DANCE_A], x.actions[DANCE_B]
    scene.render.fps = 30
    scene.frame_start, scene.frame_end = p["scene_frames"]
    # Side by side: Xbot at the origin, Ybot 1.5 m to its left (+X) (world coordinates, Z up).
    x.arm.location -= Vector((x.hips.x, x.hips.y, 0.0))
    y.arm.location -= Vector((y.hips.x - 1.5, y.hips.y, 0.0))
    bpy.context.view_layer.update()
    for robot in (x, y):
        robot.bind = {bn.name: robot.arm.matrix_world @ bn.matrix_local for bn in robot.arm.data.bones}
        robot.hips = robot.bind[HIPS].translation.copy()

    def keys(robot, poses):
        robot.rest()
        robot.mesh.shape_key_add(name="Basis", from_mix=False)
        for i, pose in enumerate(poses, 1):
            pose()
            co = robot.coordinates(world=False)
            robot.mesh.shape_key_add(name=f"pose {i:02d}", from_mix=False).data.foreach_set("co", co)
        robot.rest()

    keys(x, [lambda f=f: x.play(a, f) for f in p["source_train"]])
    keys(y, [lambda f=f: y.drive(x.play(b, f), x) for f in p["target_train"]])

    # Ybot truth: a copy of Ybot's mesh and rig, its rig keyed with the retargeted dance A.
    truth_arm = y.arm.copy()
    truth_arm.data = y.arm.data.copy()
    truth_arm.name = truth_arm.data.name = "Ybot truth Rig"
    truth_arm.location.x += 1.5  # beside Ybot when shown
    scene.collection.objects.link(truth_arm)
    truth = y.mesh.copy()
    truth.data = y.mesh.data.copy()
    truth.name = truth.data.name = "Ybot truth"
    truth.shape_key_clear()
    scene.collection.objects.link(truth)
    truth.parent = truth_arm
    for m in truth.modifiers:
        if m.type == "ARMATURE":
            m.object = truth_arm
    truth_robot = Robot.__new__(Robot)
    truth_robot.__dict__.update(y.__dict__)
    truth_robot.arm, truth_robot.mesh = truth_arm, truth
    bpy.context.view_layer.update()
    truth_robot.bind = {bn.name: truth_arm.matrix_world @ bn.matrix_local for bn in truth_arm.data.bones}
    action = bpy.data.actions.new("Ybot truth dance")
    meshes = (x.mesh, y.mesh, truth)
    for o in meshes:  # only the rigs need evaluating while the dance is keyed
        o.hide_viewport = True
    for f in range(p["scene_frames"][0], p["scene_frames"][1] + 1):
        truth_robot.drive(x.play(a, f), x)
        for pb in truth_arm.pose.bones:
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = pb.matrix_basis.to_quaternion()
            pb.location = pb.matrix_basis.translation
        (truth_arm.animation_data or truth_arm.animation_data_create()).action = action
        for pb in truth_arm.pose.bones:
            pb.keyframe_insert("rotation_quaternion", frame=f)
            if pb.bone.parent is None:
                pb.keyframe_insert("location", frame=f)
        truth_arm.animation_data.action = None  # drive() must not see the action while keying
    truth_arm.animation_data.action = action
    for o in meshes:
        o.hide_viewport = False
    truth.hide_set(True)
    truth.hide_render = True
    truth_arm.hide_set(True)

    # Xbot dances dance A; Ybot's rig is baked away (its poses live in its shape keys).
    x.arm.animation_data_create().action = a
    for m in list(y.mesh.modifiers):
        if m.type == "ARMATURE":
            y.mesh.modifiers.remove(m)
    world = y.mesh.matrix_world.copy()
    y.mesh.parent = None
    y.mesh.matrix_world = world
    bpy.data.objects.remove(y.arm)
    for action in list(bpy.data.actions):
        if action not in (a, truth_arm.animation_data.action) and action.users == 0:
            bpy.data.actions.remove(action)
    scene.frame_set(scene.frame_start)
    scene["autodt_robots_version"] = [SCRIPT_VERSION, frames]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp.blend"
    bpy.ops.wm.save_as_mainfile(filepath=tmp, compress=True)
    os.replace(tmp, path)


def _number(args, name, default):
    if name not in args:
        return default
    value = int(args[args.index(name) + 1])
    if value < 1:
        raise ValueError(f"{name} needs a whole number of at least 1")
    return value


def _pair_is_current(output, frames, tests):
    try:
        with open(os.path.join(output, "robots.json")) as f:
            info = json.load(f)
    except (OSError, ValueError):
        return False
    return [info.get("version"), info.get("frames"), info.get("tests")] == [SCRIPT_VERSION, frames, tests]


def _scene_is_current(path, frames):
    if not os.path.exists(path):
        return False
    bpy.ops.wm.open_mainfile(filepath=path)
    version = bpy.context.scene.get("autodt_robots_version")
    return version is not None and list(version) == [SCRIPT_VERSION, frames]


def main(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    data = args[args.index("--data") + 1] if "--data" in args else os.path.join(ROOT, "..", "shared", "data", "rigged")
    output = args[args.index("--output") + 1] if "--output" in args else None
    scene = args[args.index("--scene") + 1] if "--scene" in args else None
    if output is None and scene is None:
        output = os.path.join(ROOT, "build", "data", "robots")
    force = "--force" in args
    try:
        frames, tests = _number(args, "--frames", FRAMES), _number(args, "--tests", TESTS)
    except ValueError as e:
        print(f"make_robot_pair: {e}", file=sys.stderr)
        return 2
    if not all(os.path.isfile(os.path.join(data, f"{n}.glb")) for n in CHARACTERS):
        log(f"skipped: needs {os.path.join(data, 'Xbot.glb')} and Ybot.glb (the shared data folder is absent)")
        return 0
    try:
        import numpy  # noqa: F401
    except ImportError:
        print("make_robot_pair: Blender's glTF importer needs numpy: install python3-numpy "
              "(bash scripts/install-deps.sh)", file=sys.stderr)
        return 1
    todo_pair = output is not None and (force or not _pair_is_current(output, frames, tests))
    todo_scene = scene is not None and (force or not _scene_is_current(scene, frames))
    if output is not None and not todo_pair:
        log(f"{output} is up to date")
    if scene is not None and not todo_scene:
        log(f"{scene} is up to date")
    if todo_pair:
        info = make_pair(load(data), output, frames, tests)
        log(f"wrote {output}: {frames + 1} Xbot shapes ({info['source']['vertices']} vertices, "
            f"{info['source']['parts']} parts), {frames + 1} Ybot shapes ({info['target']['vertices']} vertices, "
            f"{info['target']['parts']} parts), {tests} test poses with truth each way")
    if todo_scene:
        make_scene(load(data), scene, frames)
        log(f"wrote {scene}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
