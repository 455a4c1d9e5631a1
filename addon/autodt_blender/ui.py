"""The AutoDT panel in the 3D viewport's sidebar."""

import os
import textwrap

import bpy

from . import native, operators
from .core.job import format_duration


def wrapped(layout, context, text, icon="NONE"):
    """Labels of `text` wrapped to the panel's width (the first line carries the icon)."""
    width = max(16, int((context.region.width if context.region else 300) / 11))
    for i, line in enumerate(textwrap.wrap(text, width) or [""]):
        layout.label(text=line, icon=icon if i == 0 else "BLANK1")


def draw_set(layout, spec, title, context):
    box = layout.box()
    row = box.row()
    row.label(text=title)
    row.prop(spec, "kind", text="")
    if spec.kind == "OBJECTS":
        box.prop(spec, "collection", text="")
    else:
        box.prop(spec, "object", text="")
    if spec.kind == "ANIMATION":
        box.prop(spec, "use_scene_range")
        if not spec.use_scene_range:
            row = box.row(align=True)
            row.prop(spec, "frame_start")
            row.prop(spec, "frame_end")
            row.prop(spec, "frame_step")


class AUTODT_PT_panel(bpy.types.Panel):
    bl_label = "AutoDT"
    bl_idname = "AUTODT_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "AutoDT"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        problem = native.problem()
        if problem:
            box = layout.box()
            box.alert = True
            wrapped(box, context, problem, icon="ERROR")

        draw_set(layout, settings.source, "Source Set", context)
        draw_set(layout, settings.target, "Target Set", context)

        box = layout.box()
        row = box.row()
        row.label(text="Training")
        row.prop(settings, "preset", text="")
        row = box.row(align=True)
        row.prop(settings, "seed")
        row.prop(settings, "threads")
        box.prop(settings, "hyper", text="", icon="PREFERENCES")
        box.prop(settings, "models_dir", text="Models")
        job = operators.state.job
        if job is None:
            box.operator("autodt.train", icon="PLAY")
        else:
            status = job.status
            col = box.column(align=True)
            col.label(text=status.stage_title, icon="TIME")
            col.prop(context.window_manager.autodt, "progress", text=f"{status.iteration} / {status.total}"
                     if status.total else "starting", slider=True)
            if status.eta_s is not None and status.eta_s >= 0:
                wrapped(col, context, f"{format_duration(status.eta_s)} left in this stage, "
                                      f"{format_duration(status.elapsed_s)} so far")
            if status.losses:
                wrapped(col, context, status.losses_text(6))
            if status.stage_message:
                wrapped(col, context, status.stage_message, icon="INFO")
            box.operator("autodt.cancel", icon="CANCEL")

        box = layout.box()
        box.label(text="Transfer")
        row = box.row()
        if settings.model_dir:
            row.label(text=os.path.basename(settings.model_dir.rstrip(os.sep)), icon="CHECKMARK")
        else:
            row.label(text="No model yet", icon="DOT")
        row.operator("autodt.load_model", text="Load", icon="FILEBROWSER")
        draw_set(box, settings.animation, "Animation", context)
        box.prop(settings, "result_object", text="Result On")
        row = box.row()
        row.prop(settings, "result_mode", expand=True)
        box.prop(settings, "root_motion")
        box.operator("autodt.transfer", icon="SHAPEKEY_DATA")

        level, text = operators.state.message
        if text:
            box = layout.box()
            box.alert = level == "ERROR"
            wrapped(box, context, text, icon="ERROR" if level == "ERROR" else "INFO")
            box.operator("autodt.dismiss", icon="X")


def register():
    bpy.utils.register_class(AUTODT_PT_panel)


def unregister():
    bpy.utils.unregister_class(AUTODT_PT_panel)
