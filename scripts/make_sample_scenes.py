"""Builds the sample scenes in sample_scenes/ procedurally (nothing is downloaded or committed):

    blender --background --factory-startup --python scripts/make_sample_scenes.py \
        [-- [--output DIR] [--poses N] [--detail N] [--force] [--robots]]

sample_scenes/tube_to_bar.blend
    "Tube"  the source character: a round tube tapering towards its tip, on a 4-bone chain ("Tube
            Rig"), with 40 example poses (--poses) as shape keys (after "Basis") and a 48-frame crawl
            (an arching bend wave travelling along it, with a sway, moving forward) on its rig,
            frames 1-48.
    "Bar"   the target character: a tapering square bar of other proportions and vertex count on its
            own 5-bone chain, with 40 example poses of its own as shape keys (the rig is baked away).
Example poses are moments of the same kind of crawl at random phases and strengths (independently
drawn for each character), plus a little noise: examples of how a character moves. The taper and the
one-sided arching keep a pose apart from its reverse and its mirror, which look alike to the light
field distance that links the two characters.
sample_scenes/robots.blend (with --robots, only when ../shared/data/rigged is present)
    "Xbot"  a jointed robot of 97 parts dancing (frames 1-334) with 50 example poses as shape keys;
    "Ybot"  the robot's other build (176 parts) with 50 poses of another dance as shape keys; and
            "Ybot truth" (hidden), the answer: Ybot driven by Xbot's dance. Made by
            scripts/make_robot_pair.py (see there); --poses sets the number of example poses.
The two share no vertices, no correspondence and no paired poses: what VC-GAN is for. Deterministic;
a scene that exists and was made by this script's version is kept unless --force.
--detail N (default 1) makes both meshes N times finer along and around (about N^2 times the
vertices: 4 gives a Tube of 8258 and a Bar of 3890) in tube_to_bar_xN.blend, for measuring speed.
"""

import math
import os
import random
import sys

import bpy

SCRIPT_VERSION = 3
POSES = 40
FRAMES = 48


def tube_mesh(name, length, radius, rings, segments, square=False, taper=0.5):
    """A closed tube along +Y from 0 to length, its radius shrinking by the fraction `taper` towards the
    tip: `rings` rings of `segments` vertices and a centre vertex at each end (one manifold component)."""
    verts, faces = [], []
    for r in range(rings):
        y = length * r / (rings - 1)
        for s in range(segments):
            a = 2 * math.pi * s / segments
            x, z = math.cos(a), math.sin(a)
            if square:  # project the circle onto the square of the same half-width
                m = max(abs(x), abs(z))
                x, z = x / m, z / m
            scale = radius * (1.0 - taper * r / (rings - 1))
            verts.append((scale * x, y, scale * z))
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            faces.append((a, b, b + segments, a + segments))
    start, end = len(verts), len(verts) + 1
    verts += [(0.0, 0.0, 0.0), (0.0, length, 0.0)]
    last = (rings - 1) * segments
    for s in range(segments):
        faces.append((start, (s + 1) % segments, s))
        faces.append((end, last + s, last + (s + 1) % segments))
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def rig(obj, bones, length):
    """An armature of `bones` equal bones along +Y deforming obj with smooth weights along the chain."""
    data = bpy.data.armatures.new(f"{obj.name} Rig")
    arm = bpy.data.objects.new(f"{obj.name} Rig", data)
    bpy.context.scene.collection.objects.link(arm)
    arm.location = obj.location
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    step = length / bones
    for i in range(bones):
        bone = data.edit_bones.new(f"bone{i}")
        bone.head = (0.0, i * step, 0.0)
        bone.tail = (0.0, (i + 1) * step, 0.0)
        if parent:
            bone.parent = parent
            bone.use_connect = True
        parent = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    groups = [obj.vertex_groups.new(name=f"bone{i}") for i in range(bones)]
    for v in obj.data.vertices:
        t = min(max(v.co.y / step - 0.5, 0.0), bones - 1.0)  # position along the bone centres
        i = min(int(t), bones - 2) if bones > 1 else 0
        f = t - i
        groups[i].add([v.index], 1.0 - f, "REPLACE")
        if bones > 1:
            groups[i + 1].add([v.index], f, "REPLACE")
    modifier = obj.modifiers.new("Armature", "ARMATURE")
    modifier.object = arm
    for pb in arm.pose.bones:
        pb.rotation_mode = "XYZ"
    return arm


def evaluated_coordinates(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    co = [0.0] * (3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", co)
    evaluated.to_mesh_clear()
    return co


def crawl_pose(phase, strength, i):
    """Bone i's rotation at `phase` (radians; the cycle is 4 pi, the sway's period) of the crawl."""
    return (strength * 0.6 * (0.5 + 0.5 * math.sin(phase - 1.1 * i)), 0.0, strength * 0.2 * math.sin(phase / 2 - 0.7 * i))


def bake_poses(obj, arm, rng, count, noise):
    """Adds `count` shape keys, each the mesh deformed by the rig in the crawl at a random phase and
    strength, every bone's angles perturbed by up to `noise` radians."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    for k in range(count):
        phase, strength = rng.uniform(0.0, 4 * math.pi), rng.uniform(0.5, 1.1)
        for i, pb in enumerate(arm.pose.bones):
            pb.rotation_euler = [a + rng.uniform(-noise, noise) for a in crawl_pose(phase, strength, i)]
        bpy.context.view_layer.update()
        co = evaluated_coordinates(obj)
        key = obj.shape_key_add(name=f"pose {k + 1:02d}", from_mix=False)
        key.data.foreach_set("co", co)
    for pb in arm.pose.bones:
        pb.rotation_euler = (0.0, 0.0, 0.0)


def crawl(arm, frames, step):
    """An arching bend wave travelling along the chain, moving the root forward: a caterpillar crawl."""
    bones = arm.pose.bones
    for frame in range(1, frames + 1):
        phase = 2 * math.pi * (frame - 1) / 24
        for i, pb in enumerate(bones):
            pb.rotation_euler = crawl_pose(phase, 1.0, i)
            pb.keyframe_insert("rotation_euler", frame=frame)
        bones[0].location = (0.0, step * (frame - 1), 0.05 * math.sin(2 * phase))
        bones[0].keyframe_insert("location", frame=frame)


def make_tube_to_bar(path, poses=POSES, detail=1):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAMES
    rng = random.Random(20181)

    tube = tube_mesh("Tube", 4.0, 0.35, rings=32 * detail + 1, segments=16 * detail)
    tube_rig = rig(tube, 4, 4.0)
    bake_poses(tube, tube_rig, rng, poses, math.radians(3))
    crawl(tube_rig, FRAMES, 0.04)

    bar = tube_mesh("Bar", 3.0, 0.3, rings=20 * detail + 1, segments=12 * detail, square=True)
    bar.location.x = 3.0
    bar_rig = rig(bar, 5, 3.0)
    bar_rig.location = bar.location
    bake_poses(bar, bar_rig, rng, poses, math.radians(3))
    bar.modifiers.remove(bar.modifiers["Armature"])
    bpy.data.objects.remove(bar_rig)
    bar.vertex_groups.clear()
    scene.frame_set(1)
    scene["autodt_sample_version"] = [SCRIPT_VERSION, poses, detail]
    tmp = path + ".tmp.blend"
    bpy.ops.wm.save_as_mainfile(filepath=tmp, compress=True)
    os.replace(tmp, path)


def main(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    output = os.path.join(root, "sample_scenes")
    force = "--force" in args
    if "--output" in args:
        output = args[args.index("--output") + 1]
    poses = int(args[args.index("--poses") + 1]) if "--poses" in args else POSES
    detail = int(args[args.index("--detail") + 1]) if "--detail" in args else 1
    if detail < 1 or poses < 1:
        print("make_sample_scenes: --poses and --detail need a whole number of at least 1", file=sys.stderr)
        return 2
    os.makedirs(output, exist_ok=True)
    if "--robots" in args:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import make_robot_pair
        return make_robot_pair.main(["--", "--scene", os.path.join(output, "robots.blend")]
                                    + (["--frames", str(poses)] if "--poses" in args else [])
                                    + (["--force"] if force else []))
    path = os.path.join(output, "tube_to_bar.blend" if detail == 1 else f"tube_to_bar_x{detail}.blend")
    if not force and os.path.exists(path) and _version(path) in ([SCRIPT_VERSION, poses, detail],
                                                                 [SCRIPT_VERSION, poses] if detail == 1 else None):
        print(f"make_sample_scenes: {path} is up to date")
        return 0
    make_tube_to_bar(path, poses, detail)
    print(f"make_sample_scenes: wrote {path}")
    return 0


def _version(path):
    try:
        bpy.ops.wm.open_mainfile(filepath=path)
    except RuntimeError:
        return None
    version = bpy.context.scene.get("autodt_sample_version")
    return list(version) if version is not None and hasattr(version, "__len__") else None


if __name__ == "__main__":
    sys.exit(main(sys.argv))
