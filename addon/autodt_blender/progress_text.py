"""How a training job's progress reads to a person (the panel, the status bar, the batch script's
lines): the six stages in plain words, durations, the total time left. Needs no bpy."""

import re

#: Training's stages in the order they run, as the worker names them, with a title in plain words.
#: Light field rendering ("lfd") is the first part of the similarity stage.
STAGES = (
    ("prepare", "Reading shapes"),
    ("vae_source", "Source poses"),
    ("vae_target", "Target poses"),
    ("simnet", "Silhouettes"),
    ("cyclegan", "Pose mapping"),
    ("choice", "Choosing the method"),
)
_ALIASES = {"lfd": "simnet"}
#: Stages whose length is like an earlier one's, used to estimate them before they start.
_LIKE = {"vae_target": "vae_source"}
#: Stages of seconds (a handful of transfers), counted as no time in the estimates and the percentage.
_SHORT = {"choice"}


def stage_key(stage):
    return _ALIASES.get(stage, stage)


def stage_number(stage):
    """1-based position of the stage among STAGES; 0 before the first event."""
    key = stage_key(stage)
    for i, (name, _) in enumerate(STAGES):
        if name == key:
            return i + 1
    return 0


def stage_title(stage):
    key = stage_key(stage)
    return dict(STAGES).get(key, key or "Starting")


def format_duration(seconds):
    if seconds is None or seconds < 0:
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


def stage_line(status):
    """"Stage 2 of 6: Learning the source poses" (or "Starting")."""
    k = stage_number(status.stage)
    if k == 0:
        return "Starting"
    return f"Stage {k} of {len(STAGES)}: {stage_title(status.stage)}"


def total_left(status):
    """(seconds, exact): the time left in all stages. exact is False when a later stage has not been
    timed yet (the seconds are then a lower bound: what is left of the current stage and the later
    stages whose length an earlier one shows). (None, False) when nothing is known."""
    if status.eta_s is None or status.eta_s < 0:
        return None, False
    k = stage_number(status.stage)
    seconds, exact = status.eta_s, True
    for name, _ in STAGES[k:]:
        like = _LIKE.get(name)
        if name in _SHORT:
            continue
        if like in status.stage_seconds:
            seconds += status.stage_seconds[like]
        else:
            exact = False
    return seconds, exact


def time_left_text(status):
    """The Training box's last row: "About 1 min 05 s left"; a lower bound ("At least 40 s left") only
    when it says something: while later stages are not timed, "at least 0 s" at 73% said nothing."""
    seconds, exact = total_left(status)
    if seconds is None or (not exact and seconds < 10):
        return "Estimating the time left"
    return f"{'About' if exact else 'At least'} {format_duration(seconds)} left"


#: The losses training reports, in plain words (the worker's keys are the paper's).
LOSS_TITLES = {"recon": "Shape error", "kl": "Spread of the poses", "l1": "Silhouette error",
               "sim": "Pose likeness", "cycle": "Round-trip error", "adv": "Realism", "disc": "Realism judge",
               "retrieval": "Nearest example"}


def loss_title(key):
    return LOSS_TITLES.get(key, key)


#: The worker's notes in jargon, said plainly (a pattern and its replacement).
_PLAIN = ((r"added (\d+) blends of shapes with their nearest neighbour in feature space",
           r"added \1 in-between poses (each shape blended with the one most like it)"),
          (r"\bACAP features\b", "pose descriptions"),
          (r"\bLFD\b", "silhouettes"))


def plain_note(text):
    for pattern, replacement in _PLAIN:
        text = re.sub(pattern, replacement, text)
    return text


def percent(status):
    return int(round(100 * status.fraction))


#: The text progress bar's filled and empty cells (block elements: every interface font has them, and
#: both are as wide as each other).
BAR_FILLED, BAR_EMPTY = "\u2588", "\u2591"


def bar(fraction, cells):
    """A progress bar of `cells` characters, the fraction of them filled (rounded down, so that it
    is full only at the end)."""
    filled = int(cells * min(1.0, max(0.0, fraction)))
    return BAR_FILLED * filled + BAR_EMPTY * (cells - filled)


def overall_percent(status):
    """How far training is as a whole, 0-100: the finished stages and the current one's fraction,
    each long stage an equal share (the stages' lengths are not known before they run)."""
    k = stage_number(status.stage)
    if k == 0:
        return 0
    long_stages = len(STAGES) - len(_SHORT)
    return min(100, int(100 * (k - 1 + status.fraction) / long_stages))


def status_bar_line(status):
    """One short line for the status bar: "AutoDT training: stage 2 of 6, 40%, at least 1 min 05 s left"."""
    k = stage_number(status.stage)
    text = "AutoDT training"
    if k:
        text += f": stage {k} of {len(STAGES)}, {percent(status)}%"
    seconds, exact = total_left(status)
    if seconds is not None and (exact or seconds >= 10):
        text += f", {'' if exact else 'at least '}{format_duration(seconds)} left"
    return text


def losses_text(status, limit=6):
    return "  ".join(f"{k} {v:.4g}" for k, v in list(sorted(status.losses.items()))[:limit])


def summary(status):
    """One line for logs: stage, iteration/total, time left."""
    text = stage_line(status)
    if status.total > 0:
        text += f" ({status.iteration}/{status.total})"
    seconds, exact = total_left(status)
    if seconds is not None and (exact or seconds >= 10):
        text += f", {'about' if exact else 'at least'} {format_duration(seconds)} left"
    return text


def reading_lines(job):
    """The frame reader's progress (a core.frame_reading.ReadJob) in the Training box's words, under
    its title: ("Frame 120 of 250", "About 12 s left")."""
    count = f"Frame {job.done} of {job.total}" if job.done else f"Starting on {job.total} frames"
    seconds = job.seconds_left()
    left = f"About {format_duration(seconds)} left" if seconds is not None else "Estimating the time left"
    return count, left


def reading_status_line(job):
    """The status bar's line while the frame reader reads for training: "AutoDT: reading frame 120 of
    250, about 12 s left"."""
    seconds = job.seconds_left()
    text = f"AutoDT: reading frame {job.done} of {job.total}"
    return text + (f", about {format_duration(seconds)} left" if seconds is not None else "")


def transfer_progress(run):
    """(what it does now, fraction done, seconds left or None) of a pipeline.TransferRun: the worker's
    steps (the frames it finished, after each piece of 16, with the native transfer's estimate of the
    time left), then the shape keys written, counted."""
    total = run.total
    if run.phase == "writing":
        if run.finishing:
            return "Finishing the result", 1.0, None
        return f"Writing shape key {run.written} of {total}", run.written / total, None
    status = run.job.status
    if status.stage == "transferring":
        if status.iteration <= 0:
            return f"Transferring {total} frames", 0.0, None
        left = status.eta_s if status.eta_s >= 0 else None
        return f"Transferring frame {status.iteration} of {total}", status.iteration / total, left
    if status.stage == "loading":
        return "Loading the model", 0.0, None
    return f"Handing {total} frames to the transfer", 0.0, None


def transfer_lines(run):
    """The Transfer box's rows under its title: (what it does now, the time left). A count is said
    short ("Frame 48 of 250", "Shape key 120 of 250"): the box is as narrow as the sidebar, and the
    status bar has the long line."""
    what, _, left = transfer_progress(run)
    status = run.job.status
    if run.phase == "writing" and not run.finishing:
        what = f"Shape key {run.written} of {run.total}"
    elif run.phase != "writing" and status.stage == "transferring" and status.iteration > 0:
        what = f"Frame {status.iteration} of {run.total}"
    if left is not None:
        return what, f"About {format_duration(left)} left" if left >= 1 else "Almost done"
    return what, "" if run.phase == "writing" else "Estimating the time left"


def transfer_status_line(run):
    """The status bar's line while transferring: "AutoDT: transferring 250 frames, about 12 s left"."""
    what, _, left = transfer_progress(run)
    text = f"AutoDT: {what[0].lower()}{what[1:]}"
    return text + (f", about {format_duration(left)} left" if left is not None and left >= 1 else "")
