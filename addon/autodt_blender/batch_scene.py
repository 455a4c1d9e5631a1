"""A batch description's cast from the open .blend (scripts/batch_transfer.py --batch).

Sets named as objects or collections ({object = "Tube"}, {collection = "Tubes"}) are read as the panel
reads them (shape keys, the collection's meshes, an object evaluated over frames) and written as OBJ
folders under `<results>/sets/<character>/`, so that the batch runs on files every worker can read
from the shared path, keyed on their content like any other set. After the run each transferred
animation goes back into the scene: the result as shape keys, keyed on the animation's frames, on a
copy of its target character named "<target> <animation> from <source>" (made once, updated after)."""

import dataclasses
import os
import shutil

import bpy

from . import native, scene_io
from .core.batch import description, plan
from .core.shapes import InputError, check_set

#: The custom property on a result copy naming its (pair, animation) task, to find it again.
RESULT_OF = "autodt batch result of"


def export_scene_sets(batch, context):
    """The batch with every scene set written out as files (its SetRef a path), and {(character,
    animation): frame numbers} of the scene animations (None for the examples). Raises InputError
    naming the description's key for a set that is not in the scene or cannot be read."""
    folder = os.path.join(batch.results, "sets")
    frames, characters = {}, {}
    for name, character in batch.characters.items():
        examples = _exported(character.examples, os.path.join(folder, name, "examples"), False, context, frames,
                             (name, None))
        animations = {a: _exported(r, os.path.join(folder, name, a), True, context, frames, (name, a))
                      for a, r in character.animations.items()}
        characters[name] = dataclasses.replace(character, examples=examples, animations=animations)
    return dataclasses.replace(batch, characters=characters), frames


def _exported(ref, folder, animation, context, frames, key):
    if not ref.in_scene:
        return ref
    data = _read(ref, animation, context)
    check_set(data, min_shapes=1 if animation else 2)
    frames[key] = data.frames or list(range(context.scene.frame_start, context.scene.frame_start + len(data)))
    m = native.load()
    tmp = folder + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    for i, shape in enumerate(data.shapes):
        m.write_obj(os.path.join(tmp, f"{i:04d}.obj"), shape, data.faces)
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)
    return description.SetRef(ref.key, path=folder)


def _read(ref, animation, context):
    """The ShapeData of a scene set, through a scratch set spec of the scene's AutoDT settings."""
    spec = context.scene.autodt.animation
    where = bpy.data.filepath or "the open scene"
    if ref.collection:
        collection = bpy.data.collections.get(ref.collection)
        if collection is None:
            raise InputError(f"{ref.key}: no collection '{ref.collection}' in {where}")
        spec.kind, spec.collection = "OBJECTS", collection
        return scene_io.read_set(spec, ref.key, context)
    obj = bpy.data.objects.get(ref.object)
    if obj is None:
        raise InputError(f"{ref.key}: no object '{ref.object}' in {where}")
    if obj.type != "MESH":
        raise InputError(f"{ref.key}: '{ref.object}' is not a mesh object (it is of type {obj.type})")
    spec.object = obj
    has_keys = obj.data.shape_keys is not None and len(obj.data.shape_keys.key_blocks) > 0
    spec.kind = "ANIMATION" if animation or ref.frames or not has_keys else "SHAPE_KEYS"
    spec.use_scene_range = not ref.frames
    if ref.frames:
        spec.frame_start, spec.frame_end, spec.frame_step = ref.frames
    return scene_io.read_set(spec, ref.key, context)


def result_target(batch, name):
    """The scene object a character's results are written on: its object, or its collection's first
    mesh (natural order); None for a character given as files."""
    ref = batch.characters[name].examples
    if ref.object:
        return bpy.data.objects.get(ref.object)
    if ref.collection:
        collection = bpy.data.collections.get(ref.collection)
        meshes = sorted((o for o in collection.all_objects if o.type == "MESH"), key=lambda o: scene_io.natural_key(o.name))
        return meshes[0] if meshes else None
    return None


def write_results(batch, exported_plan, frames, context):
    """Writes every finished transfer of the plan whose target is in the scene on its copy; returns the
    lines saying what was written (and what could not be)."""
    m = native.load()
    lines = []
    for task in exported_plan.transfers:
        source, target_name = task.pair.split("->")
        animation = task.id.split("/", 1)[1]
        base = result_target(batch, target_name)
        if base is None or plan.transfer_done(task) is None:
            continue
        copy = _result_copy(base, task.id, f"{base.name} {animation} from {source}", context)
        results = [m.read_mesh(path)[0] for path in plan.set_files(task.output)]
        if any(len(r) != 3 * len(copy.data.vertices) for r in results):
            lines.append(f"{task.id}: not written: '{copy.name}' has {len(copy.data.vertices)} vertices, the results "
                         f"{len(results[0]) // 3}")
            continue
        anim_frames = frames.get((source, animation)) or list(range(context.scene.frame_start,
                                                                    context.scene.frame_start + len(results)))
        names = scene_io.write_result(copy, results, anim_frames, f"{source} {animation}")
        lines.append(f"{task.id}: {len(names)} shape keys on '{copy.name}'")
    return lines


def _result_copy(base, task_id, name, context):
    for obj in bpy.data.objects:
        if obj.get(RESULT_OF) == task_id:
            return obj
    copy = scene_io.make_copy(base, context)
    copy.name = name
    copy[RESULT_OF] = task_id
    return copy
