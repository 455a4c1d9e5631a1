"""The scene's AutoDT settings (saved with the .blend): the three sets, training and result options."""

import bpy


SET_KINDS = [
    ("SHAPE_KEYS", "Shape Keys", "The shape keys of one mesh object (the first key is the rest shape)", "SHAPEKEY_DATA", 0),
    ("OBJECTS", "Objects", "The mesh objects of a collection, all with the same mesh topology (in name order)",
     "OUTLINER_COLLECTION", 1),
    ("ANIMATION", "Animated", "One object (armature, modifiers) evaluated over a frame range", "ARMATURE_DATA", 2),
]

PRESETS = [
    ("fast", "Fast", "Our default: quality close to the paper's in minutes on a CPU"),
    ("paper", "Paper", "The paper's iteration counts and batch sizes (much slower)"),
    ("tiny", "Tiny", "A few iterations, for trying the pipeline (poor quality)"),
]


def _is_mesh(self, obj):
    return obj.type == "MESH"


class AutodtSetSpec(bpy.types.PropertyGroup):
    kind: bpy.props.EnumProperty(name="Kind", items=SET_KINDS, default="SHAPE_KEYS")
    object: bpy.props.PointerProperty(name="Object", type=bpy.types.Object, poll=_is_mesh)
    collection: bpy.props.PointerProperty(name="Collection", type=bpy.types.Collection)
    use_scene_range: bpy.props.BoolProperty(
        name="Scene Range", default=True, description="Evaluate over the scene's frame range")
    frame_start: bpy.props.IntProperty(name="Start", default=1)
    frame_end: bpy.props.IntProperty(name="End", default=24)
    frame_step: bpy.props.IntProperty(name="Step", default=1, min=1)


class AutodtSettings(bpy.types.PropertyGroup):
    source: bpy.props.PointerProperty(type=AutodtSetSpec)
    target: bpy.props.PointerProperty(type=AutodtSetSpec)
    animation: bpy.props.PointerProperty(type=AutodtSetSpec)
    preset: bpy.props.EnumProperty(name="Preset", items=PRESETS, default="fast")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0, description="Random seed of training")
    threads: bpy.props.IntProperty(
        name="Threads", default=0, min=0, max=256,
        description="Threads for training and transfer (0: the add-on preferences' value)")
    hyper: bpy.props.StringProperty(
        name="Hyperparameters", default="",
        description="Overrides of the preset, as KEY=VALUE separated by spaces (e.g. gan.iterations=200 "
                    "vae.lr=0.0005); the keys are those of autodt train --list-params")
    models_dir: bpy.props.StringProperty(
        name="Models Folder", subtype="DIR_PATH", default="",
        description="Where trained models are kept (empty: the add-on preferences' folder)")
    model_dir: bpy.props.StringProperty(
        name="Model", default="",
        description="The trained model used for transfer (set by Train or Load Model)")
    result_mode: bpy.props.EnumProperty(
        name="Result", default="TARGET",
        items=[("TARGET", "On Target", "Add the result's shape keys to the target object"),
               ("COPY", "On a Copy", "Add them to a copy of the target object")])
    result_object: bpy.props.PointerProperty(
        name="Target Object", type=bpy.types.Object, poll=_is_mesh,
        description="The object that receives the result (empty: the target set's object)")
    root_motion: bpy.props.BoolProperty(
        name="Root Motion", default=True,
        description="Move the result's centre the way the animation's centre moves (scaled to the target)")


class AutodtRuntime(bpy.types.PropertyGroup):
    """Not saved state of the panel: the running job's progress (0..100)."""
    progress: bpy.props.FloatProperty(name="Progress", subtype="PERCENTAGE", min=0, max=100, default=0)


classes = (AutodtSetSpec, AutodtSettings, AutodtRuntime)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.autodt = bpy.props.PointerProperty(type=AutodtSettings)
    bpy.types.WindowManager.autodt = bpy.props.PointerProperty(type=AutodtRuntime)


def unregister():
    del bpy.types.WindowManager.autodt
    del bpy.types.Scene.autodt
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
