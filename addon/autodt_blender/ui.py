"""The AutoDT panel in the 3D viewport's sidebar (N), tab AutoDT: a main panel with the messages and
four collapsible sub-panels (Sets, Training, Transfer, Advanced), and a line in the status bar while
training runs. Laid out to read at the sidebar's default width: labels left of their fields (property
split), messages wrapped to the region's width, the Training panel the same height whether training or
not."""

import os

import blf
import bpy

from . import native, operators, progress_text, scene_io


def _text_width(text):
    """Width in pixels of text in the interface's label font."""
    style = bpy.context.preferences.ui_styles[0].widget_label
    scale = bpy.context.preferences.system.ui_scale
    if bpy.app.version >= (4, 0, 0):
        blf.size(0, style.points * scale)
    else:
        blf.size(0, style.points * scale, 72)
    return blf.dimensions(0, text)[0]


def wrap(text, width):
    """Lines of text, broken at spaces, each at most `width` pixels wide (a longer word is cut)."""
    lines = []
    for paragraph in text.split("\n"):
        line = ""
        for word in paragraph.split(" "):
            candidate = f"{line} {word}" if line else word
            if line and _text_width(candidate) > width:
                lines.append(line)
                line = word
            else:
                line = candidate
        lines.append(line)
    return lines


def _label_width(context, indent=1):
    """The pixels a label has in a box of the sidebar: the region's width less margins and an icon."""
    width = context.region.width if context.region else 300
    scale = context.preferences.system.ui_scale
    return max(60, width - (30 + 22 * indent) * scale)


def wrapped(layout, context, text, icon="NONE", active=True):
    col = layout.column(align=True)
    col.active = active
    for i, line in enumerate(wrap(text, _label_width(context))):
        col.label(text=line, icon=icon if i == 0 else "BLANK1")


def hint(layout, context, text):
    """A greyed note under a field that says what its blank or zero means (Blender 3.x has no
    placeholders)."""
    wrapped(layout, context, text, icon="BLANK1", active=False)


def draw_message(layout, context):
    level, text = operators.message(context.scene)
    if not text:
        return
    box = layout.box()
    box.alert = level == "ERROR"
    lines = wrap(text, _label_width(context, indent=2))
    row = box.row(align=True)
    row.label(text=lines[0], icon="ERROR" if level == "ERROR" else "INFO")
    row.operator("autodt.dismiss", text="", icon="X", emboss=False)
    col = box.column(align=True)
    for line in lines[1:]:
        col.label(text=line, icon="BLANK1")


def draw_set(layout, spec, title, context):
    col = layout.column()
    col.label(text=title)
    col.use_property_split = True
    col.use_property_decorate = False
    col.prop(spec, "kind")
    if spec.kind == "OBJECTS":
        col.prop(spec, "collection")
    else:
        col.prop(spec, "object")
    if spec.kind == "ANIMATION":
        col.prop(spec, "use_scene_range")
        if not spec.use_scene_range:
            sub = col.column(align=True)
            sub.prop(spec, "frame_start", text="Frames Start")
            sub.prop(spec, "frame_end", text="End")
            sub.prop(spec, "frame_step", text="Step")


class AutodtPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "AutoDT"


class AUTODT_PT_panel(AutodtPanel, bpy.types.Panel):
    bl_label = "AutoDT"
    bl_idname = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        problem = native.problem()
        if problem:
            box = layout.box()
            box.alert = True
            wrapped(box, context, problem, icon="ERROR")
        draw_message(layout, context)


class AUTODT_PT_sets(AutodtPanel, bpy.types.Panel):
    bl_label = "Sets"
    bl_idname = "AUTODT_PT_sets"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        settings = context.scene.autodt
        draw_set(self.layout, settings.source, "Source: poses of the character that moves", context)
        self.layout.separator()
        draw_set(self.layout, settings.target, "Target: poses of the character to animate", context)


def _model_name(folder):
    return os.path.basename(folder.rstrip(os.sep)) if folder else ""


class AUTODT_PT_training(AutodtPanel, bpy.types.Panel):
    bl_label = "Training"
    bl_idname = "AUTODT_PT_training"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(settings, "preset")
        col.prop(settings, "seed")
        # Three rows whether training or not, so nothing below moves when training starts or ends.
        job = operators.state.job
        box = layout.box()
        rows = box.column(align=True)
        if job is None:
            if settings.model_dir:
                rows.label(text="Model ready", icon="CHECKMARK")
                rows.label(text=_model_name(settings.model_dir), icon="BLANK1")
            else:
                rows.label(text="Not trained for these sets yet", icon="DOT")
                rows.label(text="Train takes minutes (Fast preset)", icon="BLANK1")
            rows.label(text="", icon="BLANK1")
            layout.operator("autodt.train", icon="PLAY")
        else:
            status = job.status
            rows.label(text=progress_text.stage_line(status), icon="TIME")
            if hasattr(rows, "progress"):  # Blender 4.0+
                rows.progress(factor=status.fraction, text=f"{progress_text.percent(status)}%")
            else:
                bar = rows.row()
                bar.enabled = False  # the bar follows the job; it is not for editing
                bar.prop(context.window_manager.autodt, "progress", text=f"{progress_text.percent(status)}%",
                         slider=True)
            rows.label(text=progress_text.time_left_line(status), icon="BLANK1")
            layout.operator("autodt.cancel", icon="CANCEL")


class AUTODT_PT_training_details(AutodtPanel, bpy.types.Panel):
    bl_label = "Details"
    bl_idname = "AUTODT_PT_training_details"
    bl_parent_id = "AUTODT_PT_training"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        job = operators.state.job
        if job is not None:
            status = job.status
            if status.total:
                layout.label(text=f"Iteration {status.iteration} of {status.total}")
            layout.label(text=f"This stage: {progress_text.format_duration(status.eta_s)} left, "
                              f"{progress_text.format_duration(status.elapsed_s)} so far")
            if status.losses:
                layout.label(text="Losses (lower is better):")
                for key, value in sorted(status.losses.items()):
                    layout.label(text=f"{key}  {value:.4g}", icon="BLANK1")
            for note in status.messages[-3:]:
                wrapped(layout, context, note, icon="INFO")
        elif settings.model_dir:
            wrapped(layout, context, f"Model folder: {settings.model_dir}")
        else:
            wrapped(layout, context, "Training's stages, losses and notes show here while it runs.", active=False)


class AUTODT_PT_transfer(AutodtPanel, bpy.types.Panel):
    bl_label = "Transfer"
    bl_idname = "AUTODT_PT_transfer"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        row = layout.row(align=True)
        if settings.model_dir:
            row.label(text=_model_name(settings.model_dir), icon="CHECKMARK")
        else:
            row.label(text="No model: Train or Load", icon="DOT")
        row.operator("autodt.load_model", text="", icon="FILEBROWSER")
        draw_set(layout, settings.animation, "Animation of the source", context)
        layout.separator()
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(settings, "result_object")
        if settings.result_object is None:
            target = scene_io.result_object(settings)
            hint(col, context, f"Blank: {target.name if target else 'the target object'} (the target set's)")
        col.prop(settings, "result_mode", expand=True)
        col.prop(settings, "output_kind", expand=True)
        col.prop(settings, "root_motion")
        layout.prop(settings, "live_preview", toggle=True, icon="PLAY" if not settings.live_preview else "PAUSE")
        row = layout.row()
        row.scale_y = 1.3
        row.operator("autodt.transfer", text="Bake" if settings.live_preview else "Transfer", icon="SHAPEKEY_DATA")
        layout.operator("autodt.remove_results", icon="TRASH")


class AUTODT_PT_advanced(AutodtPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_idname = "AUTODT_PT_advanced"
    bl_parent_id = "AUTODT_PT_panel"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(settings, "threads")
        if settings.threads == 0:
            hint(col, context, "0: the preferences' value (0 there: all cores)")
        col.prop(settings, "models_dir", text="Models")
        if not settings.models_dir:
            hint(col, context, "Blank: the preferences' folder")
        col.prop(settings, "cache_dir", text="Caches")
        if not settings.cache_dir:
            hint(col, context, "Blank: autodt_cache beside the .blend file")
        layout.label(text="Overrides of the preset:")
        layout.prop(settings, "hyper", text="")
        if not settings.hyper:
            hint(layout, context, "Blank: the preset as it is. Click a setting below to add it.")


class AUTODT_PT_parameters(AutodtPanel, bpy.types.Panel):
    bl_label = "Settings of the Preset"
    bl_idname = "AUTODT_PT_parameters"
    bl_parent_id = "AUTODT_PT_advanced"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.autodt
        try:
            table = native.parameters()
        except native.NativeUnavailable:
            self.layout.label(text="(the native module is missing)")
            return
        col = self.layout.column(align=True)
        for row in table:
            value = row.get(settings.preset, "")
            text = f"{row['key']} = {value:g}" if isinstance(value, (int, float)) else f"{row['key']} = {value}"
            op = col.operator("autodt.add_override", text=text, emboss=False)
            op.key, op.value, op.meaning = row["key"], f"{value:g}" if isinstance(value, (int, float)) else str(value), \
                row.get("meaning", "")


def draw_status_bar(self, context):
    """Training's progress in the status bar, on every workspace, with Cancel."""
    job = operators.state.job
    if job is None:
        return
    row = self.layout.row(align=True)
    row.label(text=progress_text.status_bar_line(job.status), icon="TIME")
    row.operator("autodt.cancel", text="", icon="CANCEL", emboss=False)


classes = (AUTODT_PT_panel, AUTODT_PT_sets, AUTODT_PT_training, AUTODT_PT_training_details, AUTODT_PT_transfer,
           AUTODT_PT_advanced, AUTODT_PT_parameters)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.STATUSBAR_HT_header.append(draw_status_bar)


def unregister():
    bpy.types.STATUSBAR_HT_header.remove(draw_status_bar)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
