"""The AutoDT panel in the 3D viewport's sidebar (N), tab AutoDT: a main panel with the messages and
four collapsible sub-panels (Sets, Training, Transfer, Advanced) (the status bar's line while training
runs is operators.show_status). Laid out to read at the sidebar's default width: labels left of their fields (property
split), messages wrapped to the region's width, the Training panel the same height whether training or
not."""

import os
import re

import blf
import bpy

from . import native, operators, pipeline, preferences, progress_text, scene_io
from .core import cache, deformers, method_choice, next_step, timings


def _scale():
    return bpy.context.preferences.system.ui_scale or 1.0


def _text_width(text):
    """Width in the window's pixels of text in the interface's label font (blf measures at 72 dpi; the
    interface draws it at its scale, 1.04 here: measured unscaled, a line of 127 px was cut)."""
    points = bpy.context.preferences.ui_styles[0].widget_label.points
    if bpy.app.version >= (4, 0, 0):
        blf.size(0, points)
    else:
        blf.size(0, points, 72)
    return blf.dimensions(0, text)[0] * _scale()


def wrap(text, width, first_width=None):
    """Lines of text, broken at spaces, each at most `width` pixels wide (the first `first_width`, when
    given: a row that also holds buttons). A word longer than a line (a file name, a path) is broken
    after one of its own separators (- _ / .) where it can, only then where it must."""
    lines = []
    for paragraph in text.split("\n"):
        line = ""
        for piece, joined in _pieces(paragraph.split(" "), width):
            candidate = f"{line}{'' if joined else ' '}{piece}" if line else piece
            limit = first_width if first_width is not None and not lines else width
            if line and _text_width(candidate) > limit:
                lines.append(line)
                line = piece
            else:
                line = candidate
        lines.append(line)
    return lines


def _pieces(words, width):
    """(piece, joined) of the words: a word too long for a line comes as the parts between its
    separators (joined: True for a part that continues the word), each part too long cut where it must."""
    for word in words:
        parts = [word] if _text_width(word) <= width else [p for p in re.split(r"(?<=[-_/.])", word) if p]
        for i, part in enumerate(parts):
            joined = i > 0
            while _text_width(part) > width and len(part) > 1:
                cut = len(part) - 1
                while cut > 1 and _text_width(part[:cut]) > width:
                    cut -= 1
                yield part[:cut], joined
                part, joined = part[cut:], True
            yield part, joined


def fit(text, width):
    """text, cut to `width` pixels with an ellipsis when it is wider."""
    if _text_width(text) <= width:
        return text
    while len(text) > 1 and _text_width(text + "\u2026") > width:
        text = text[:-1]
    return text.rstrip() + "\u2026"


#: The pixels (at scale 1) a box takes from a label with an icon in the sidebar: in the 229-pixel
#: sidebar a line of 130 px fitted, one of 132 px was cut.
BOX_MARGIN = 100


def _label_width(context, margin=90):
    """The pixels a label with an icon has in the sidebar: the region's width less `margin` (panel and
    box margins, the icon; more for a button on the same row)."""
    width = context.region.width if context.region else 300
    return max(60, width - margin * _scale())


def wrapped(layout, context, text, icon="NONE", active=True, width=None):
    col = layout.column(align=True)
    col.active = active
    for i, line in enumerate(wrap(text, width or _label_width(context))):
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


#: The message box's rows: always this many, so that nothing below it moves when a message comes,
#: goes or grows (a longer message is cut, with a button that shows it whole).
MESSAGE_ROWS = 3
_ICONS = {"ERROR": "ERROR", "WARNING": "ERROR", "INFO": "INFO", "CUE": "FORWARD", "PREVIEW": "PLAY"}


def message_now(context):
    """(kind, text, offer) the message box shows: the live preview's frame while it runs, else the
    panel's message (offer: what the panel offers for it, see operators.TRAIN_ANYWAY), else the next
    step (kind CUE)."""
    scene = context.scene
    settings = scene.autodt
    if settings.live_preview:
        target = scene_io.result_object(settings)
        return "PREVIEW", (f"Previewing frame {scene.frame_current} on '{target.name if target else '?'}'. "
                           f"Bake writes every frame."), ""
    level, text = operators.message(scene)
    if text:
        return level or "INFO", text, settings.message_offer
    if operators.looking_up():
        return "CUE", "Looking for a model of these sets: their frames are read in the background.", ""
    if operators.state.job is not None or operators.state.reading is not None:
        return "CUE", "It runs in the background; you can keep working.", ""
    results = pipeline.results_object(settings, scene)
    result = results or scene_io.result_object(settings)
    has_results = results is not None and (settings.result_mode == "COPY" or any(scene_io.result_names(results)))
    chosen = all((spec.collection if spec.kind == "OBJECTS" else spec.object) is not None
                 for spec in (settings.source, settings.target))
    return "CUE", next_step.next_step(chosen, bool(settings.model_dir), result.name if result else None,
                                      has_results), ""


def draw_message(layout, context):
    """The message box: MESSAGE_ROWS rows whatever it says, Dismiss (and the whole message, when cut)
    on its first row."""
    kind, text, _ = message_now(context)
    box = layout.box()
    box.alert = kind in ("ERROR", "WARNING")
    col = box.column(align=True)
    rows = MESSAGE_ROWS
    width = _label_width(context, margin=BOX_MARGIN)
    buttons = 1 if kind in ("INFO", "WARNING", "ERROR") else 0  # Dismiss
    lines = wrap(text, width, first_width=width - buttons * 22 * _scale())
    cut = len(lines) > rows
    if cut:  # the whole-message button too
        lines = wrap(text, width, first_width=width - (buttons + 1) * 22 * _scale())
        lines = lines[:rows - 1] + [fit(" ".join(lines[rows - 1:]), width)]
    lines += [""] * (rows - len(lines))
    first = col.row(align=True)
    first.label(text=lines[0], icon=_ICONS.get(kind, "INFO"))
    if cut:
        first.operator("autodt.show_message", text="", icon="TEXT", emboss=False)
    if kind in ("INFO", "WARNING", "ERROR"):
        first.operator("autodt.dismiss", text="", icon="X", emboss=False)
    for line in lines[1:]:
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
    """The set's title and kind on one row, its object or collection below across the whole width (in
    the field column a name such as 'Mannequin' was cut to 'Manne...'), the frame range of an animated
    object under it."""
    labelled(layout, title).prop(spec, "kind", text="")
    layout.prop(spec, "collection" if spec.kind == "OBJECTS" else "object", text="")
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


def preset_hint(settings, context):
    """What training takes here, in a sentence: the preset's time for these sets, measured or scaled
    from a run of other sizes (core/timings.py), and the other presets' where known."""
    folder = pipeline.models_dir(settings, context)
    sizes = operators.state.set_sizes
    title = cache.PRESET_TITLES.get(settings.preset, settings.preset)
    if sizes is None:
        return f"{title}: its time shows once the sets are read."
    estimate = timings.estimate(folder, settings.preset, sizes)
    others = [f"{name} {progress_text.format_duration(other[0])}" for preset, name in cache.PRESET_TITLES.items()
              if preset != settings.preset and (other := timings.estimate(folder, preset, sizes)) is not None]
    if estimate is None:
        text = f"{title}: not timed on this computer yet."
    else:
        seconds, measured = estimate
        text = f"{title}: about {progress_text.format_duration(seconds)} " \
               f"({'measured here' if measured else 'scaled from a run here'})."
    return text + (f" {', '.join(others)}." if others else "")


class AUTODT_PT_training(AutodtPanel, bpy.types.Panel):
    bl_label = "Training"
    bl_idname = "AUTODT_PT_training"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        labelled(layout, "Preset").prop(settings, "preset", text="")
        # Four rows whether training or not, so nothing below moves when training starts or ends.
        job, reading = operators.state.job, operators.state.reading
        rows = layout.box().column(align=True)
        if reading is not None:
            title = "Looking for a model" if operators.looking_up() else "Reading the frames"
            count, left = progress_text.reading_lines(reading)
            rows.label(text=title, icon="TIME")
            rows.label(text=count, icon="BLANK1")
            self.draw_bar(rows, context, reading.done / reading.total if reading.total else 0.0)
            rows.label(text=left, icon="BLANK1")
            row = layout.row(align=True)
            if operators.looking_up():
                row.operator("autodt.train", icon="PLAY")
            row.operator("autodt.cancel", icon="CANCEL")
        elif job is None:
            width = _label_width(context, margin=BOX_MARGIN)
            if settings.model_dir:
                lines = wrap(f"Model ready: {operators.model_name(settings.model_dir)}, trained for these sets and "
                             f"options", width)
            else:
                lines = wrap(f"Not trained yet for these sets. {preset_hint(settings, context)}", width)
            for i, line in enumerate(lines[:4] + [""] * (4 - len(lines))):
                rows.label(text=line, icon=("CHECKMARK" if settings.model_dir else "DOT") if i == 0 else "BLANK1")
            if message_now(context)[2] == operators.TRAIN_ANYWAY:  # a warning about the sets' poses
                layout.operator("autodt.train", text="Train Anyway", icon="PLAY").anyway = True
            else:
                layout.operator("autodt.train", icon="PLAY")
        else:
            status = job.status
            k = progress_text.stage_number(status.stage)
            rows.label(text=f"Stage {k} of {len(progress_text.STAGES)}" if k else "Starting", icon="TIME")
            rows.label(text=progress_text.stage_title(status.stage) if k else "", icon="BLANK1")
            self.draw_bar(rows, context, status.fraction)
            rows.label(text=progress_text.time_left_text(status), icon="BLANK1")
            layout.operator("autodt.cancel", icon="CANCEL")

    @staticmethod
    def draw_bar(rows, context, fraction):
        percent = f"{int(round(100 * fraction))}%"
        if hasattr(rows, "progress"):  # Blender 4.0+
            rows.progress(factor=fraction, text=percent)
        else:  # 3.x has no progress widget, and a read-only slider is drawn greyed out: a bar of text
            cells = int((_label_width(context, BOX_MARGIN) - _text_width(f" {percent}"))
                        // _text_width(progress_text.BAR_FILLED))
            rows.label(text=f"{progress_text.bar(fraction, max(4, cells))} {percent}", icon="BLANK1")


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
                layout.label(text=f"Step {status.iteration} of {status.total}")
            wrapped(layout, context, f"This stage: {progress_text.format_duration(status.eta_s)} left, "
                                     f"{progress_text.format_duration(status.elapsed_s)} so far")
            if status.losses:
                layout.label(text="Errors (lower is better):")
                for key, value in sorted(status.losses.items()):
                    layout.label(text=f"{progress_text.loss_title(key)}  {value:.4g}", icon="BLANK1")
            for note in status.messages[-3:]:
                wrapped(layout, context, progress_text.plain_note(note), icon="INFO")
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
            wrapped(layout, context, "Training's stages, errors and notes show here while it runs.", active=False)


class AUTODT_PT_transfer(AutodtPanel, bpy.types.Panel):
    bl_label = "Transfer"
    bl_idname = "AUTODT_PT_transfer"
    bl_parent_id = "AUTODT_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.autodt
        row = layout.row(align=True)
        if settings.model_dir:  # its name in two rows at most, the first beside Load Model
            # 120: the label's icon and margins, and the button (at 75, "Mannequin to Soldier," was cut).
            name = wrap(operators.model_name(settings.model_dir), _label_width(context),
                        first_width=_label_width(context, 120))
            row.label(text=name[0], icon="CHECKMARK")
            row.operator("autodt.load_model", text="", icon="FILEBROWSER")
            if len(name) > 1:
                layout.label(text=fit(" ".join(name[1:]), _label_width(context)), icon="BLANK1")
        else:
            row.label(text="No model yet", icon="DOT")
            row.operator("autodt.load_model", text="", icon="FILEBROWSER")
        draw_set(layout, settings.animation, "Animation")
        col = layout.column()
        labelled(col, "Result").prop(settings, "result_object", text="")
        target = scene_io.result_object(settings)
        if settings.result_object is None:
            hint(labelled(col, ""), context, f"Blank: {target.name if target else 'the target'}")
        col.row().prop(settings, "result_mode", expand=True)
        if settings.result_mode == "COPY":
            col.prop(settings, "keep_copies")
            copy = pipeline.remembered_copy(settings, context.scene)
            if copy is not None and not settings.keep_copies:
                hint(labelled(col, ""), context, f"Writes on '{copy.name}' again")
        col.row().prop(settings, "output_kind", expand=True)
        labelled(col, "").prop(settings, "root_motion")
        self.draw_deformers(layout, context, settings)
        row = layout.row(align=True)
        row.prop(settings, "live_preview", text="Preview", toggle=True,
                 icon="PAUSE" if settings.live_preview else "PLAY")
        row.operator("autodt.remove_results", text="Remove", icon="TRASH")
        run = operators.state.transfer
        if run is not None:
            rows = layout.box().column(align=True)
            what, left = progress_text.transfer_lines(run)
            rows.label(text=fit(f"Transfer onto '{run.inputs.target_name}'", _label_width(context, BOX_MARGIN)),
                       icon="TIME")
            rows.label(text=what, icon="BLANK1")
            AUTODT_PT_training.draw_bar(rows, context, progress_text.transfer_progress(run)[1])
            rows.label(text=left, icon="BLANK1")
            row = layout.row()
            row.scale_y = 1.3
            row.operator("autodt.cancel_transfer", text="Cancel Transfer", icon="CANCEL")
            return
        row = layout.row()
        row.scale_y = 1.3
        row.operator("autodt.transfer", text="Bake" if settings.live_preview else "Transfer", icon="SHAPEKEY_DATA")

    @staticmethod
    def draw_deformers(layout, context, settings):
        """A warning when the result object's own modifiers would move a shape-key result again, with
        the two fixes: a point cache after them, or muting them."""
        obj = pipeline.results_object(settings, context.scene) or scene_io.result_object(settings)
        if settings.output_kind != "SHAPE_KEYS" or obj is None or obj.type != "MESH":
            return
        names = scene_io.moving_modifiers(obj)
        if not names:
            return
        box = layout.box()
        box.alert = True
        wrapped(box, context, f"'{obj.name}' has {deformers.describe(scene_io.modifier_stack(obj), names)}, which "
                              f"moves the result again.", icon="ERROR")
        col = box.column(align=True)
        col.operator("autodt.use_point_cache", text="Write a Point Cache After It" if len(names) == 1 else
                     "Write a Point Cache After Them")
        col.operator("autodt.mute_deformers", text="Mute It" if len(names) == 1 else "Mute Them")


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
