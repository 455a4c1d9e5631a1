"""The scene's AutoDT settings (saved with the .blend, restored by undo): the three sets, training and
result options, the model in use and the panel's message. Every property says in plain words what it
does and what a blank or zero means."""

import bpy

SET_KINDS = [
    ("SHAPE_KEYS", "Shape Keys", "The shape keys of one mesh object; the first key is the rest shape",
     "SHAPEKEY_DATA", 0),
    ("OBJECTS", "Objects", "The mesh objects of a collection, all with the same mesh, in name order; the first is "
     "the rest shape", "OUTLINER_COLLECTION", 1),
    ("ANIMATION", "Animated", "One mesh object as its armature and modifiers move it, frame by frame",
     "ARMATURE_DATA", 2),
]

PRESETS = [
    ("fast", "Fast", "Good results in minutes on an ordinary computer (the default)"),
    ("paper", "Paper", "The original paper's settings: a little better, many times slower"),
    ("tiny", "Tiny", "Seconds, poor results: for trying things out"),
]

OUTPUT_KINDS = [
    ("SHAPE_KEYS", "Shape Keys", "One shape key per frame, each keyed to show on its frame"),
    ("POINT_CACHE", "Point Cache", "One point cache file (.pc2) played by a Mesh Cache modifier: no key per frame"),
]


def _is_mesh(self, obj):
    return obj.type == "MESH"


def _sets_changed(self, context):
    from . import operators  # registered after this module; the callback runs later
    operators.sets_changed(context, animation_only=self.path_from_id() == "autodt.animation")


def _preview_toggled(self, context):
    from . import operators
    operators.preview_toggled(self, context)


class AutodtSetSpec(bpy.types.PropertyGroup):
    kind: bpy.props.EnumProperty(name="Kind", items=SET_KINDS, default="SHAPE_KEYS",
                                 description="Where the shapes of this set come from", update=_sets_changed)
    object: bpy.props.PointerProperty(
        name="Object", type=bpy.types.Object, poll=_is_mesh, update=_sets_changed,
        description="The mesh object whose shape keys (or animation) make this set")
    collection: bpy.props.PointerProperty(
        name="Collection", type=bpy.types.Collection, update=_sets_changed,
        description="The collection whose mesh objects make this set, one shape each")
    use_scene_range: bpy.props.BoolProperty(
        name="Scene Frames", default=True, update=_sets_changed,
        description="Use the scene's start and end frames; off: choose the frames below")
    frame_start: bpy.props.IntProperty(name="Start", default=1, update=_sets_changed,
                                       description="First frame to use")
    frame_end: bpy.props.IntProperty(name="End", default=24, update=_sets_changed,
                                     description="Last frame to use")
    frame_step: bpy.props.IntProperty(name="Step", default=1, min=1, update=_sets_changed,
                                      description="Use every n-th frame (1: every frame)")


class AutodtSettings(bpy.types.PropertyGroup):
    source: bpy.props.PointerProperty(type=AutodtSetSpec, description="The character whose poses are learnt "
                                      "and whose animation is transferred")
    target: bpy.props.PointerProperty(type=AutodtSetSpec, description="The character that receives the animation")
    animation: bpy.props.PointerProperty(type=AutodtSetSpec, description="The source character's animation")
    preset: bpy.props.EnumProperty(name="Preset", items=PRESETS, default="fast", update=_sets_changed,
                                   description="How long and how carefully to train")
    seed: bpy.props.IntProperty(
        name="Seed", default=0, min=0, update=_sets_changed,
        description="Another seed trains another model from the same shapes; the same seed gives the same model")
    threads: bpy.props.IntProperty(
        name="Threads", default=0, min=0, max=256, update=_sets_changed,
        description="How many processor cores training and transfer use (0: the add-on preferences' value, "
                    "whose 0 means all cores)")
    hyper: bpy.props.StringProperty(
        name="Overrides", default="", update=_sets_changed,
        description="Changes to the preset's settings, as KEY=VALUE separated by spaces (blank: the preset as "
                    "it is). Click a setting listed below to add it")
    models_dir: bpy.props.StringProperty(
        name="Models Folder", subtype="DIR_PATH", default="", update=_sets_changed,
        description="Where trained models are kept (blank: the folder set in the add-on preferences)")
    model_dir: bpy.props.StringProperty(
        name="Model", default="",
        description="The trained model used for transfer (set by Train, found for these sets, or Load Model)")
    result_mode: bpy.props.EnumProperty(
        name="Result", default="TARGET",
        items=[("TARGET", "On Target", "Add the result to the target object itself"),
               ("COPY", "On a Copy", "Add the result to a copy of the target object, placed beside it")],
        description="Which object receives the result")
    result_copy: bpy.props.PointerProperty(
        name="Result Copy", type=bpy.types.Object,
        description="The copy the last Transfer On a Copy made: the next one writes there again, and Remove "
                    "deletes it")
    keep_copies: bpy.props.BoolProperty(
        name="New Copy Each Time", default=False,
        description="Each Transfer On a Copy makes a new copy and keeps the earlier ones; off: it replaces "
                    "the result on the copy made last")
    result_object: bpy.props.PointerProperty(
        name="Result Object", type=bpy.types.Object, poll=_is_mesh,
        description="The object that receives the result (blank: the target set's object)")
    output_kind: bpy.props.EnumProperty(
        name="Output", items=OUTPUT_KINDS, default="SHAPE_KEYS", description="How the result is stored")
    cache_dir: bpy.props.StringProperty(
        name="Cache Folder", subtype="DIR_PATH", default="",
        description="Where point cache files are written (blank: a folder 'autodt_cache' beside the .blend file, "
                    "or in the models folder while the file is not saved)")
    root_motion: bpy.props.BoolProperty(
        name="Root Motion", default=True,
        description="Move the result across the scene the way the animation moves (scaled to the target's size); "
                    "off: it stays in place")
    live_preview: bpy.props.BoolProperty(
        name="Live Preview", default=False, update=_preview_toggled,
        description="Show the transferred pose of the current frame on the result object while you scrub or "
                    "play, without writing anything; Bake writes the result")
    message_level: bpy.props.StringProperty(name="Message Level", default="",
                                            description="INFO, WARNING or ERROR: the kind of the panel's message")
    message_offer: bpy.props.StringProperty(name="Message Offer", default="",
                                            description="What the message offers to do (TRAIN_ANYWAY), or blank")
    message_text: bpy.props.StringProperty(name="Message", default="",
                                           description="The panel's last message")


classes = (AutodtSetSpec, AutodtSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.autodt = bpy.props.PointerProperty(type=AutodtSettings)


def unregister():
    del bpy.types.Scene.autodt
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
