"""The AutoDT panel in the 3D viewport's sidebar (N), tab AutoDT: a main panel with the messages and
four collapsible sub-panels (Sets, Training, Transfer, Advanced) (the status bar's line while training
runs is operators.show_status). Laid out to read at the sidebar's default width: labels left of their fields (property
split), messages wrapped to the region's width, the Training panel the same height whether training or
not."""

import os

import blf
import bpy

from . import native, operators, pipeline, preferences, progress_text, scene_io
from .core import method_choice


def _scale():
    return bpy.context.preferences.system.ui_scale or 1.0


def _text_width(text):
    """Width in pixels of text in the interface's label font (blf measures at the window's scale)."""
    points = bpy.context.preferences.ui_styles[0].widget_label.points
    if bpy.app.version >= (4, 0, 0):
        blf.size(0, points)
    else:
        blf.size(0, points, 72)
    return blf.dimensions(0, text)[0]


def wrap(text, width):
    """Lines of text, broken at spaces, each at most `width` pixels wide (a longer word, such as a path,
    is broken where it must)."""
    lines = []
    for paragraph in text.split("\n"):
        line = ""
        for word in _pieces(paragraph.split(" "), width):
            candidate = f"{line} {word}" if line else word
            if line and _text_width(candidate) > width:
                lines.append(line)
                line = word
            else:
                line = candidate
        lines.append(line)
    return lines


def _pieces(words, width):
    """The words, each longer than width cut into pieces that fit."""
    for word in words:
        while _text_width(word) > width and len(word) > 1:
            cut = len(word) - 1
            while cut > 1 and _text_width(word[:cut]) > width:
                cut -= 1
            yield word[:cut]
            word = word[cut:]
        yield word


def _label_width(context, margin=90):
    """The pixels a label with an icon has in the sidebar: the region's width less `margin` (panel and
    box margins, the icon; more for a button on the same row)."""
    width = context.region.width if context.region else 300
    return max(60, width - margin * _scale())


def wrapped(layout, context, text, icon="NONE", active=True):
    col = layout.column(align=True)
    col.active = active
    for i, line in enumerate(wrap(text, _label_width(context))):
        col.label(text=line, icon=icon if i == 0 else "BLANK1")


def hint(layout, context, text, in_field_column=True):
    """A greyed note under a field that says what its blank or zero means (Blender 3.x has no
    placeholders), wrapped to the field's column (see labelled) or the whole width."""
    region = context.region.width if context.region else 300
    width = region * (1 - LABEL_FRACTION) - 45 * _scale() if in_field_column else _label_width(context)
    col = layout.column(align=True)
    col.active = False
    for line in wrap(text, width):
        col.label(text=line)


def draw_message(layout, context):
    """The panel's message in a box: its first line beside the Dismiss button, so that however long
    the message, Dismiss stays in view at the top."""
    level, text = operators.message(context.scene)
    if not text:
        return
    box = layout.box()
    box.alert = level == "ERROR"
    first = wrap(text, _label_width(context, margin=130))[0]  # less the Dismiss button
    rest = text[len(first):].strip()
    row = box.row(align=True)
    row.label(text=first, icon="ERROR" if level == "ERROR" else "INFO")
    row.operator("autodt.dismiss", text="", icon="X", emboss=False)
    if rest:
        col = box.column(align=True)
        for line in wrap(rest, _label_width(context, margin=100)):
            col.label(text=line, icon="BLANK1")


LABEL_FRACTION = 0.36


def labelled(layout, text):
    """A row split into a right-aligned label (36%) and the field's column, for the narrow sidebar
    (property split gives labels 40% and cuts the fields' text)."""
    split = layout.split(factor=LABEL_FRACTION)
    label = split.row()
    label.alignment = "RIGHT"
    label.label(text=text)
    return split.column()


def draw_set(layout, spec, title):
    """The set's title and kind on one row, its object or collection below (the field as wide as the
    sidebar allows, so that names read), the frame range of an animated object under it."""
    labelled(layout, title).prop(spec, "kind", text="")
    labelled(layout, "").prop(spec, "collection" if spec.kind == "OBJECTS" else "object", text="")
    if spec.kind == "ANIMATION":
        col = labelled(layout, "")
        col.prop(spec, "use_scene_range")
        if not spec.use_scene_range:
            sub = col.column(align=True)
            sub.prop(spec, "frame_start")
            sub.prop(spec, "frame_end")
            sub.prop(spec, "frame_step")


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
        draw_set(self.layout, settings.source, "Source")
        draw_set(self.layout, settings.target, "Target")


#: How long training takes with each preset, in two lines for the Training box.
PRESET_TIME = {"fast": ("The Fast preset", "takes a few minutes"), "paper": ("The Paper preset", "takes an hour or more"),
               "tiny": ("The Tiny preset", "takes under a minute")}


class AUTODT_PT_training(AutodtPanel, bpy.types.Panel):
    bl_label = "Training"
    bl_idname = "AUTODT_PT_training"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        labelled(layout, "Preset").prop(settings, "preset", text="")
        # Four rows whether training or not, so nothing below moves when training starts or ends.
        job = operators.state.job
        rows = layout.box().column(align=True)
        if job is None:
            if settings.model_dir:
                lines = ("Model ready", operators.model_name(settings.model_dir), "trained for these sets",
                         "and options")
            else:
                lines = ("Not trained yet", "for these two sets.") + PRESET_TIME.get(settings.preset, ("", ""))
            for i, line in enumerate(lines):
                rows.label(text=line, icon=("CHECKMARK" if settings.model_dir else "DOT") if i == 0 else "BLANK1")
            layout.operator("autodt.train", icon="PLAY")
        else:
            status = job.status
            k = progress_text.stage_number(status.stage)
            rows.label(text=f"Stage {k} of {len(progress_text.STAGES)}" if k else "Starting", icon="TIME")
            rows.label(text=progress_text.stage_title(status.stage) if k else "", icon="BLANK1")
            percent = f"{progress_text.percent(status)}%"
            if hasattr(rows, "progress"):  # Blender 4.0+
                rows.progress(factor=status.fraction, text=percent)
            else:  # 3.x has no progress widget, and a read-only slider is drawn greyed out: a bar of text
                cells = int((_label_width(context) - _text_width(f" {percent}")) // _text_width(progress_text.BAR_FILLED))
                rows.label(text=f"{progress_text.bar(status.fraction, max(4, cells))} {percent}", icon="BLANK1")
            seconds, exact = progress_text.total_left(status)
            rows.label(text=(f"{'About' if exact else 'At least'} {progress_text.format_duration(seconds)} left"
                             if seconds is not None else "Estimating the time left"), icon="BLANK1")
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
            info = pipeline.model_info(settings.model_dir)
            if info is not None:
                lines = method_choice.choice_lines(info)
                wrapped(layout, context, lines[0], icon="CHECKMARK")
                for line in lines[1:]:
                    wrapped(layout, context, line, icon="BLANK1")
                for role in ("source", "target"):
                    parts = info.get(f"{role}_parts", 0)
                    if parts > 1:
                        wrapped(layout, context, f"{role.capitalize()}: {parts} parts, {info[f'{role}_ties']} ties, "
                                f"{info[f'{role}_rigid_parts']} rigid", icon="BLANK1")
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
            row.label(text=f"Model: {operators.model_name(settings.model_dir)}", icon="CHECKMARK")
        else:
            row.label(text="No model yet", icon="DOT")
        row.operator("autodt.load_model", text="", icon="FILEBROWSER")
        draw_set(layout, settings.animation, "Animation")
        col = layout.column()
        labelled(col, "Result").prop(settings, "result_object", text="")
        if settings.result_object is None:
            target = scene_io.result_object(settings)
            hint(labelled(col, ""), context, f"Blank: {target.name if target else 'the target'}")
        col.row().prop(settings, "result_mode", expand=True)
        col.row().prop(settings, "output_kind", expand=True)
        labelled(col, "").prop(settings, "root_motion")
        row = layout.row(align=True)
        row.prop(settings, "live_preview", text="Preview", toggle=True,
                 icon="PAUSE" if settings.live_preview else "PLAY")
        row.operator("autodt.remove_results", text="Remove", icon="TRASH")
        row = layout.row()
        row.scale_y = 1.3
        row.operator("autodt.transfer", text="Bake" if settings.live_preview else "Transfer", icon="SHAPEKEY_DATA")


class AUTODT_PT_advanced(AutodtPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_idname = "AUTODT_PT_advanced"
    bl_parent_id = "AUTODT_PT_panel"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        col = layout.column()
        labelled(col, "Seed").prop(settings, "seed", text="")
        labelled(col, "Threads").prop(settings, "threads", text="")
        if settings.threads == 0:
            chosen = preferences.threads(context)
            hint(labelled(col, ""), context, f"0: {chosen} (preferences)" if chosen else
                 f"0: all {os.cpu_count()} cores")
        labelled(col, "Models").prop(settings, "models_dir", text="")
        if not settings.models_dir:
            hint(labelled(col, ""), context, "Blank: the preferences' folder")
        labelled(col, "Caches").prop(settings, "cache_dir", text="")
        if not settings.cache_dir:
            hint(labelled(col, ""), context, "Blank: beside the .blend")
        layout.label(text="Overrides of the preset")
        layout.prop(settings, "hyper", text="")
        if not settings.hyper:
            hint(layout, context, "Blank: the preset as it is. Click a setting below to add it.",
                 in_field_column=False)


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
            shown = f"{value:g}" if isinstance(value, (int, float)) else str(value)
            line = col.row()
            line.alignment = "LEFT"
            op = line.operator("autodt.add_override", text=f"{row['key']} = {shown}", emboss=False)
            allowed = row.get("allowed")
            op.key, op.value = row["key"], shown
            op.meaning = row.get("meaning", "") + (f"; allowed: {allowed}" if allowed else "")


classes = (AUTODT_PT_panel, AUTODT_PT_sets, AUTODT_PT_training, AUTODT_PT_training_details, AUTODT_PT_transfer,
           AUTODT_PT_advanced, AUTODT_PT_parameters)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
