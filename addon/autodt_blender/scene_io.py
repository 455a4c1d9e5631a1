"""Reading shape sets out of a Blender scene and writing transfer results into it (bpy only; the
checks and the data live in core/)."""

import array
import math
import os
import re

import bpy

from .core import deformers, point_caches, slices
from .core.shapes import RESULT_KEY_PREFIX, InputError, ShapeData, check_members, triangulate


def natural_key(name):
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def polygons(mesh):
    """The mesh's polygons as a tuple of vertex-index tuples."""
    loops = array.array("i", [0]) * len(mesh.loops)
    mesh.loops.foreach_get("vertex_index", loops)
    starts = array.array("i", [0]) * len(mesh.polygons)
    totals = array.array("i", [0]) * len(mesh.polygons)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    return tuple(tuple(loops[s:s + t]) for s, t in zip(starts, totals))


def mesh_triangles(mesh):
    """array('i') of the mesh's triangles as core.shapes.triangulate makes them. A mesh of triangles
    only (glTF characters) is its loops as they are: for a 25k-vertex robot the polygon tuples took
    0.2 s of the main thread at each lookup."""
    totals = array.array("i", [0]) * len(mesh.polygons)
    mesh.polygons.foreach_get("loop_total", totals)
    if totals.count(3) == len(totals):
        loops = array.array("i", [0]) * len(mesh.loops)
        mesh.loops.foreach_get("vertex_index", loops)
        return loops
    return triangulate(polygons(mesh))


def coordinates(vertices):
    """array('f') of #V*3 coordinates of mesh vertices or shape-key points."""
    co = array.array("f", [0.0]) * (3 * len(vertices))
    vertices.foreach_get("co", co)
    return co


def describe(spec):
    """A short label of what a set spec points at, for messages and model names."""
    if spec.kind == "OBJECTS":
        return spec.collection.name if spec.collection else "(no collection)"
    return spec.object.name if spec.object else "(no object)"


def frame_range(spec, scene):
    if spec.use_scene_range:
        return list(range(scene.frame_start, scene.frame_end + 1, max(1, scene.frame_step)))
    return list(range(spec.frame_start, spec.frame_end + 1, spec.frame_step))


def read_set(spec, label, context):
    """The ShapeData of a set spec (properties.AutodtSetSpec); raises InputError for a missing object,
    an object that is not a mesh, no shape keys, objects of different meshes or a changing vertex count."""
    if spec.kind == "SHAPE_KEYS":
        return _read_shape_keys(spec.object, label)
    if spec.kind == "OBJECTS":
        return _read_objects(spec.collection, label)
    obj, frames = animated_mesh(spec, label), frame_range(spec, context.scene)
    if not frames:
        raise InputError(f"{label}: the frame range is empty")
    return read_animations([(obj, frames, label)], context)[0]


def _require_mesh(obj, label, what="an object"):
    if obj is None:
        raise InputError(f"{label}: choose {what}")
    if obj.type != "MESH":
        raise InputError(f"{label}: '{obj.name}' is not a mesh object (it is of type {obj.type})")


def _read_shape_keys(obj, label):
    _require_mesh(obj, label, "a mesh object with shape keys")
    keys = obj.data.shape_keys
    blocks = [kb for kb in keys.key_blocks if not kb.name.startswith(RESULT_KEY_PREFIX)] if keys else []
    if not blocks:
        raise InputError(f"{label} is empty: '{obj.name}' has no shape keys")
    return ShapeData(f"{label} ('{obj.name}')", [kb.name for kb in blocks], [coordinates(kb.data) for kb in blocks],
                     mesh_triangles(obj.data))


def _read_objects(collection, label):
    if collection is None:
        raise InputError(f"{label}: choose a collection of mesh objects")
    objects = sorted((o for o in collection.all_objects if o.type == "MESH"), key=lambda o: natural_key(o.name))
    if not objects:
        raise InputError(f"{label} is empty: collection '{collection.name}' has no mesh objects")
    polys = [polygons(o.data) for o in objects]
    check_members(f"{label} (collection '{collection.name}')",
                  [(o.name, len(o.data.vertices), p) for o, p in zip(objects, polys)])
    return ShapeData(f"{label} (collection '{collection.name}')", [o.name for o in objects],
                     [coordinates(o.data.vertices) for o in objects], triangulate(polys[0]))


def animated_mesh(spec, label):
    """The mesh object of an animated set spec; InputError when there is none or it is no mesh."""
    obj = spec.object
    if obj is None:
        raise InputError(f"{label}: choose an animated object")
    if obj.type != "MESH":
        raise InputError(f"{label}: '{obj.name}' is not a mesh object (it is of type {obj.type}); choose the mesh "
                         f"it deforms")
    return obj


def animation_label(label, obj, frames):
    return f"{label} ('{obj.name}', frames {frames[0]}-{frames[-1]})"


def read_animations(requests, context, on_frame=None):
    """The ShapeData of each (mesh object, frames, label) of `requests`, the scene evaluated once per
    frame for every object that needs it (the frame reader reads the source and target so);
    on_frame(done, total, frame) after each frame. The scene's frame is put back. InputError for an
    object whose vertex count changes."""
    scene = context.scene
    current = scene.frame_current, scene.frame_subframe
    wanted = [set(frames) for _, frames, _ in requests]
    order = sorted(set().union(*wanted))
    shapes = [[] for _ in requests]
    faces = [None] * len(requests)
    try:
        for done, frame in enumerate(order, 1):
            scene.frame_set(frame)
            depsgraph = context.evaluated_depsgraph_get()
            for i, (obj, frames, label) in enumerate(requests):
                if frame not in wanted[i]:
                    continue
                evaluated = obj.evaluated_get(depsgraph)
                mesh = evaluated.to_mesh()
                try:
                    count = len(mesh.vertices)
                    if faces[i] is None:
                        faces[i] = mesh_triangles(mesh)
                        first_count = count
                    else:
                        first_count = len(shapes[i][0]) // 3
                    if count != first_count:
                        raise InputError(f"{label}: '{obj.name}' has {count} vertices at frame {frame} but "
                                         f"{first_count} at frame {frames[0]}; its modifiers must keep the vertex "
                                         f"count")
                    shapes[i].append(coordinates(mesh.vertices))
                finally:
                    evaluated.to_mesh_clear()
            if on_frame is not None:
                on_frame(done, len(order), frame)
    finally:
        scene.frame_set(current[0], subframe=current[1])
    return [ShapeData(animation_label(label, obj, sorted(frames)), [f"frame {f}" for f in sorted(frames)], shapes[i],
                      faces[i], frames=sorted(frames)) for i, (obj, frames, label) in enumerate(requests)]


def write_library(objects, path):
    """Writes the objects, with every data-block they depend on (mesh, armature, actions), into the
    .blend file `path`, for the frame reader: about 10 ms for a 25k-vertex robot and its rig."""
    bpy.data.libraries.write(path, set(objects), fake_user=True)


def _actions(obj):
    """The actions that move obj: its own, its shape keys', its armatures' (modifier or parent), with
    their NLA strips' actions."""
    holders = [obj, obj.data.shape_keys if obj.type == "MESH" else None, obj.parent]
    holders += [m.object for m in getattr(obj, "modifiers", ()) if m.type == "ARMATURE"]
    for holder in holders:
        animation = getattr(holder, "animation_data", None) if holder is not None else None
        if animation is None:
            continue
        if animation.action is not None:
            yield animation.action
        for track in animation.nla_tracks:
            for strip in track.strips:
                if strip.action is not None:
                    yield strip.action


def animation_span(obj):
    """(first, last) whole frames that the actions moving obj cover, None when nothing animates it."""
    ranges = [action.frame_range for action in _actions(obj)]
    if not ranges:
        return None
    return int(math.floor(min(r[0] for r in ranges))), int(math.ceil(max(r[1] for r in ranges)))


def result_object(settings):
    """The object that receives results: the explicit choice, else the target set's object."""
    if settings.result_object:
        return settings.result_object
    spec = settings.target
    if spec.kind == "OBJECTS":
        if spec.collection:
            objects = sorted((o for o in spec.collection.all_objects if o.type == "MESH"),
                             key=lambda o: natural_key(o.name))
            return objects[0] if objects else None
        return None
    return spec.object


def make_copy(obj, context):
    """A copy of obj (own mesh, shape keys and shape-key action) beside it, in the same collections."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    copy.name = f"{obj.name} (autodt)"
    keys = copy.data.shape_keys
    if keys and keys.animation_data and keys.animation_data.action:
        keys.animation_data.action = keys.animation_data.action.copy()
    collections = obj.users_collection or (context.scene.collection,)
    for collection in collections:
        collection.objects.link(copy)
    copy.location.x += 1.25 * max(obj.dimensions.x, 1e-3)
    copy[COPY_OF] = obj.name
    return copy


#: The custom property that marks a copy the add-on made, naming the object it copies.
COPY_OF = "autodt copy of"


def remove_copy(obj):
    """Deletes a copy the add-on made: the object, and its mesh and shape-key action when nothing else
    uses them (their point cache files are the caller's: core/point_caches.py)."""
    mesh = obj.data
    keys = mesh.shape_keys
    action = keys.animation_data.action if keys is not None and keys.animation_data else None
    bpy.data.objects.remove(obj)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)


def result_key_name(tag, frame):
    return f"{RESULT_KEY_PREFIX}{tag} {frame:04d}"


def write_result(obj, results, frames, tag):
    """Adds one shape key per frame to obj (results: array('f') of obj's #V*3 coordinates each) and
    keys each one's value to 1 on its frame and 0 on the neighbouring frames (the previous and next
    result frames), with constant interpolation, so each frame shows its key and only its key. Keys of
    an earlier result with the same tag are replaced; every other shape key (and its animation) is
    kept. Returns the new keys' names."""
    return slices.finish(write_result_slices(obj, results, frames, tag))


def staged_key_name(tag, frame):
    """The name a result key has while its result is being written (see write_result_slices)."""
    return f"{RESULT_KEY_PREFIX}{tag} {frame:04d} (writing)"


def write_result_slices(obj, results, frames, tag, replace_every_result=False):
    """Generator (core/slices.py): write_result a key per step, `results` taken one at a time (an
    iterator is enough). Until the last result is in, the new keys are staged under names of their own
    (staged_key_name, value 0) on a copy of obj's mesh outside the scene, and nothing of obj is
    touched, so closing the generator then (Cancel), or a bad result, leaves obj as it was. Then the
    earlier result of the tag (`replace_every_result`: every result autodt wrote on obj, the copy of
    a result made again) makes way, the staged keys get their names and curves, and the copy takes the
    mesh's place (its name, and its shape-key action's); closed during that, it finishes at once (a
    half-replaced result is no state to leave). A mesh that other objects share is written in place
    (its copy would part them), and shows its staged keys meanwhile."""
    frames = list(frames)
    # Keys added to a mesh in the scene had Blender evaluate and draw it again after every slice: 0.2 s
    # of the main thread each time for a 31k-vertex robot on its rig. A mesh outside the scene is
    # neither evaluated nor drawn.
    work = obj
    if obj.data.users == 1:
        work = bpy.data.objects.new(f"{obj.name} (autodt writing)", obj.data.copy())
    added_basis = work.data.shape_keys is None
    if added_basis:
        work.shape_key_add(name="Basis", from_mix=False)
    staged = []
    try:
        for coords, frame in zip(results, frames):
            kb = work.shape_key_add(name=staged_key_name(tag, frame), from_mix=False)  # value 0, slider to 1
            staged.append(kb.name)
            kb.data.foreach_set("co", coords)
            yield
        if len(staged) != len(frames):
            raise ValueError(f"{len(staged)} results for {len(frames)} frames")
    except BaseException:
        if work is obj:
            _remove_staged(obj, staged, added_basis)
        else:
            _discard(work)
        raise
    commit = _commit_result(obj, work, staged, frames, tag, replace_every_result)
    try:
        for step in commit:  # not `yield from`: that would pass close() on to it
            yield step
    except GeneratorExit:
        slices.finish(commit)
    return [result_key_name(tag, frame) for frame in frames]


def _discard(work):
    """Deletes an object outside the scene with its mesh (the shape-key action they share stays)."""
    mesh = work.data
    bpy.data.objects.remove(work)
    bpy.data.meshes.remove(mesh)


def _remove_staged(obj, staged, added_basis):
    keys = obj.data.shape_keys
    if added_basis:
        obj.shape_key_clear()
    elif keys is not None:
        for name in staged:
            kb = keys.key_blocks.get(name)
            if kb is not None:
                obj.shape_key_remove(kb)
    obj.data.update()


def _commit_result(obj, work, staged, frames, tag, replace_every_result):
    """Generator: on `work` (obj, or the copy of its mesh), the earlier result removed with its curves,
    then the staged keys renamed and keyed on their frames, a key per step; last the copy takes the
    mesh's place on obj."""
    keys = work.data.shape_keys
    staged_names = set(staged)
    prefix = RESULT_KEY_PREFIX if replace_every_result else f"{RESULT_KEY_PREFIX}{tag} "
    old = [kb.name for kb in keys.key_blocks if kb.name.startswith(prefix) and kb.name not in staged_names]
    animation = keys.animation_data or keys.animation_data_create()
    if work is not obj and animation.action is not None:
        # The copy shares the action with the mesh in the scene, which plays it until the swap.
        animation.action = animation.action.copy()
    if animation.action is None:
        animation.action = bpy.data.actions.new(name=f"{obj.name} AutoDT")
    action = animation.action
    yield from _remove_keys_slices(work, old)
    for i, (name, frame) in enumerate(zip(staged, frames)):
        kb = keys.key_blocks[name]
        kb.name = result_key_name(tag, frame)
        fcurve = action.fcurves.new(data_path=f'key_blocks["{kb.name}"].value', action_group="AutoDT")
        before = frames[i - 1] if i > 0 else frame - 1
        after = frames[i + 1] if i + 1 < len(frames) else frame + 1
        points = ((before, 0.0), (frame, 1.0), (after, 0.0))
        fcurve.keyframe_points.add(len(points))
        for point, (x, y) in zip(fcurve.keyframe_points, points):
            point.co = (x, y)
            point.interpolation = "CONSTANT"
        fcurve.update()
        yield
    if replace_every_result:
        for name in result_names(obj)[1]:
            obj.modifiers.remove(obj.modifiers[name])
    if work is obj:
        obj.data.update()
        return
    # In a slice of its own, after which Blender evaluates and draws the whole result (0.35 s of the
    # main thread's processor time for 250 keys of a 31k-vertex robot on its rig), and the caller's
    # next step (the panel's message: another redraw) waits for the next slice.
    yield slices.END_SLICE
    _take_place(obj, work)
    yield slices.END_SLICE


def _take_place(obj, work):
    """Gives obj the mesh of `work` (an object outside the scene, deleted) in place of its own, which
    goes, with the names of the mesh and of its shape-key action."""
    old_mesh, mesh = obj.data, work.data
    old_keys = old_mesh.shape_keys
    old_action = old_keys.animation_data.action if old_keys is not None and old_keys.animation_data else None
    action = mesh.shape_keys.animation_data.action
    mesh_name = old_mesh.name
    obj.data = mesh
    bpy.data.objects.remove(work)
    if old_mesh.users == 0:
        bpy.data.meshes.remove(old_mesh)
        mesh.name = mesh_name
    if old_action is not None and old_action.users == 0:
        action_name = old_action.name
        bpy.data.actions.remove(old_action)
        action.name = action_name


def _remove_keys_slices(obj, names):
    """Generator: removes the named shape keys of obj with their animation curves, a key per step."""
    if not names:
        return
    keys = obj.data.shape_keys
    paths = {f'key_blocks["{name}"].value' for name in names}
    action = keys.animation_data.action if keys.animation_data else None
    if action is not None:
        for fcurve in [fc for fc in action.fcurves if fc.data_path in paths]:
            action.fcurves.remove(fcurve)
            yield
    for name in names:
        obj.shape_key_remove(keys.key_blocks[name])
        yield


#: The shape key the live preview writes into (replaced on every frame, never keyed).
PREVIEW_KEY = f"{RESULT_KEY_PREFIX}preview"
#: Mesh Cache modifiers the point-cache output adds are named this plus the animation's label.
CACHE_MODIFIER_PREFIX = "AutoDT "


def write_point_cache(obj, results, frames, tag, path):
    """Writes the result as the PC2 file `path` and plays it on obj through a Mesh Cache modifier named
    after the tag (replacing an earlier one of the same tag). Returns the modifier."""
    point_caches.write_pc2(path, results)
    return play_point_cache(obj, path, frames, tag)


def play_point_cache(obj, path, frames, tag):
    """Plays the PC2 file `path` (a sample per frame of `frames`) on obj through a Mesh Cache modifier
    named after the tag, replacing an earlier one of the same tag. Returns the modifier."""
    name = f"{CACHE_MODIFIER_PREFIX}{tag}"
    old = obj.modifiers.get(name)
    if old is not None:  # replaced by one at the end of the stack, after every modifier that deforms
        obj.modifiers.remove(old)
    modifier = obj.modifiers.new(name=name, type="MESH_CACHE")
    modifier.cache_format = "PC2"
    modifier.filepath = bpy.path.relpath(path) if bpy.data.filepath else path
    modifier.time_mode = "FRAME"
    modifier.play_mode = "SCENE"
    modifier.deform_mode = "OVERWRITE"
    modifier.interpolation = "NONE"
    step = frames[1] - frames[0] if len(frames) > 1 else 1
    # Scene frame f plays sample f * frame_scale - frame_start (measured on Blender 3.4): sample i on
    # frame frames[0] + i * step.
    modifier.frame_scale = 1.0 / step
    modifier.frame_start = frames[0] / step
    obj.data.update()
    return modifier


def modifier_stack(obj):
    """obj's modifiers as core.deformers takes them: (name, type, shown in the viewport or render)."""
    return [(m.name, m.type, m.show_viewport or m.show_render) for m in obj.modifiers]


def moving_modifiers(obj):
    """The names of obj's modifiers that move a shape-key result again (core/deformers.py)."""
    return deformers.moving_modifiers(modifier_stack(obj), CACHE_MODIFIER_PREFIX) if obj is not None else []


def mute_modifiers(obj, names):
    """Turns the named modifiers off in the viewport and the render."""
    for name in names:
        obj.modifiers[name].show_viewport = obj.modifiers[name].show_render = False
    obj.data.update()


def result_names(obj):
    """(shape key names, Mesh Cache modifier names) that autodt wrote on obj."""
    keys = obj.data.shape_keys.key_blocks if obj.type == "MESH" and obj.data.shape_keys else []
    return ([kb.name for kb in keys if kb.name.startswith(RESULT_KEY_PREFIX)],
            [m.name for m in obj.modifiers if m.type == "MESH_CACHE" and m.name.startswith(CACHE_MODIFIER_PREFIX)])


def point_cache_path(obj, modifier):
    return os.path.normpath(bpy.path.abspath(modifier.filepath, library=obj.library))


def played_point_caches():
    """The files the Mesh Cache modifiers autodt added play, as absolute paths, over all objects."""
    return {point_cache_path(obj, m) for obj in bpy.data.objects for m in obj.modifiers
            if m.type == "MESH_CACHE" and m.name.startswith(CACHE_MODIFIER_PREFIX)}


def remove_results(obj):
    """Removes every shape key autodt wrote on obj (results and the preview) with its animation curves,
    and its Mesh Cache modifiers (their files are the caller's: core/point_caches.py). Returns (keys,
    modifiers) removed."""
    return slices.finish(remove_results_slices(obj))


def remove_results_slices(obj, keep=()):
    """Generator (core/slices.py): remove_results a key per step, the shape keys named in `keep` left."""
    key_names, modifier_names = result_names(obj)
    keep = set(keep)
    key_names = [name for name in key_names if name not in keep]
    yield from _remove_keys_slices(obj, key_names)
    for name in modifier_names:
        obj.modifiers.remove(obj.modifiers[name])
    obj.data.update()
    return len(key_names), len(modifier_names)


def set_results_muted(obj, muted):
    """Mutes (or unmutes) autodt's result keys and Mesh Cache modifiers on obj, so the preview alone
    shows while it is on."""
    keys = obj.data.shape_keys
    for kb in keys.key_blocks if keys else ():
        if kb.name.startswith(RESULT_KEY_PREFIX) and kb.name != PREVIEW_KEY:
            kb.mute = muted
    for m in obj.modifiers:
        if m.type == "MESH_CACHE" and m.name.startswith(CACHE_MODIFIER_PREFIX):
            m.show_viewport = not muted


def current_shape(spec, scene, depsgraph):
    """array('f') of the set spec's shape shown at the scene's current frame (an animated object as it
    is evaluated now; shape keys and collection members by their index from the scene's first frame), or
    None when the set has no shape for this frame."""
    if spec.kind == "ANIMATION":
        obj = spec.object
        if obj is None or obj.type != "MESH":
            return None
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            return coordinates(mesh.vertices)
        finally:
            evaluated.to_mesh_clear()
    index = scene.frame_current - scene.frame_start
    if index < 0:
        return None
    if spec.kind == "SHAPE_KEYS":
        keys = spec.object.data.shape_keys if spec.object is not None and spec.object.type == "MESH" else None
        blocks = [kb for kb in keys.key_blocks if not kb.name.startswith(RESULT_KEY_PREFIX)] if keys else []
        return coordinates(blocks[index].data) if index < len(blocks) else None
    objects = sorted((o for o in spec.collection.all_objects if o.type == "MESH"),
                     key=lambda o: natural_key(o.name)) if spec.collection else []
    return coordinates(objects[index].data.vertices) if index < len(objects) else None


def show_preview(obj, coords):
    """Shows coords on obj through the preview shape key (made when missing, value 1)."""
    mesh = obj.data
    if mesh.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    kb = mesh.shape_keys.key_blocks.get(PREVIEW_KEY)
    if kb is None:
        kb = obj.shape_key_add(name=PREVIEW_KEY, from_mix=False)
    kb.value = 1.0
    kb.mute = False
    kb.data.foreach_set("co", coords)
    mesh.update()


def remove_preview(obj):
    keys = obj.data.shape_keys if obj is not None and obj.type == "MESH" else None
    kb = keys.key_blocks.get(PREVIEW_KEY) if keys else None
    if kb is not None:
        obj.shape_key_remove(kb)
        obj.data.update()
