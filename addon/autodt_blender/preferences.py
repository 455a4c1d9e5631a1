"""Add-on preferences: worker threads and where trained models are kept."""

import os

import bpy


class AUTODT_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    threads: bpy.props.IntProperty(
        name="Threads", default=0, min=0, max=256,
        description="Threads for training and transfer (0: all cores)")
    models_dir: bpy.props.StringProperty(
        name="Models folder", subtype="DIR_PATH", default="",
        description="Where trained models are kept (empty: Blender's user data folder, autodt/models)")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "threads")
        layout.prop(self, "models_dir")
        layout.label(text=f"Models are kept in {models_dir(context)}")


def get(context=None):
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def models_dir(context=None):
    prefs = get(context)
    if prefs and prefs.models_dir:
        return bpy.path.abspath(prefs.models_dir)
    return os.path.join(bpy.utils.user_resource("DATAFILES", path="autodt"), "models")


def threads(context=None):
    prefs = get(context)
    return prefs.threads if prefs else 0


def register():
    bpy.utils.register_class(AUTODT_AP_preferences)


def unregister():
    bpy.utils.unregister_class(AUTODT_AP_preferences)
