"""Headless AutoDT: train (or reuse) a model and transfer an animation, without the UI.

    blender --background SCENE.blend --python scripts/batch_transfer.py -- \\
        --source OBJ_OR_COLLECTION --target OBJ --animation OBJ_OR_COLLECTION \\
        [--model DIR | --cache DIR] [--preset fast|paper|tiny] [--seed N] [--threads N] [--set KEY=VALUE]... \\
        [--frames START:END[:STEP]] [--copy] [--mute-deformers] [--no-root-motion] [--export DIR] --output OUT.blend
    blender --background SCENE.blend --python scripts/batch_transfer.py -- \\
        --batch BATCH.toml [--workers N | --scheduler ADDRESS | --sequential] --output OUT.blend

Sets: a collection gives its mesh objects (same topology, name order); an object gives its shape keys,
except that --animation (and --source without shape keys) gives an object deformed by modifiers or an
armature evaluated over the scene's frame range (or --frames).
--target OBJ: its shape keys are the target set, and the result (one shape key per frame, keyed with
constant interpolation) is added to it (to a copy with --copy).
A result object with its own armature or other deforming modifier would move the result again: the
script says so in one line, and --mute-deformers turns those modifiers off on it. A set with fewer
different poses than training needs (frames past the end of an action) is said in one line too.
--model DIR: use the model in DIR when there is one, else train into DIR. --cache DIR: keep models in
DIR keyed on the sets and options, so a repeated run reuses its model. Default: the add-on's models
folder, keyed the same way.
Training runs in the add-on's worker process while this script waits and prints its progress; Ctrl-C
cancels it (a second Ctrl-C stops the worker at once). The scene file is never written (an --output
naming it is refused); OUT.blend (and the --export folder) appear only when everything succeeded, and
outputs that could not be written (--output a folder, --export a file) are refused before training. Exit status: 0 success,
1 failure or cancelled (one line naming the problem), 2 bad arguments.
--batch BATCH.toml: a whole cast (see scripts/autodt_batch.py, the same description), its sets given
as objects or collections of SCENE.blend ({object = "Tube"}, {collection = "Tubes"}) or as folders.
The scene's sets are written out as OBJ folders beside the results, the batch runs there
(scripts/autodt_batch.py: on Dask, only what is missing), and each transferred animation comes back
as shape keys on a copy of its target, saved in OUT.blend. Exit status as autodt_batch.py's: 1 when
some task failed (each named in one line; the rest ran and were written).
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import traceback

import addon_utils
import bpy

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Usage(Exception):
    pass


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise Usage(message)


def frame_range(text):
    """START:END[:STEP] with END >= START and STEP >= 1, as a tuple of ints."""
    parts = text.split(":")
    try:
        numbers = [int(x) for x in parts]
    except ValueError:
        numbers = None
    if numbers is None or len(numbers) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected START:END[:STEP] (whole numbers), got '{text}'")
    start, end, step = numbers[0], numbers[1], numbers[2] if len(numbers) == 3 else 1
    if step < 1:
        raise argparse.ArgumentTypeError(f"STEP must be at least 1, got {step} in '{text}'")
    if end < start:
        raise argparse.ArgumentTypeError(f"END must not be before START, got '{text}'")
    return start, end, step


def non_negative(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def parse(argv):
    p = Parser(prog="batch_transfer.py", description="Headless AutoDT train + transfer")
    p.add_argument("--source", required=True, help="source set: collection or object")
    p.add_argument("--target", required=True, help="target object (its shape keys are the target set)")
    p.add_argument("--animation", required=True, help="animation: animated object or collection")
    p.add_argument("--output", required=True, help="the .blend file to write (never the input file)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--model", help="model folder: used when it holds a model, else trained into")
    group.add_argument("--cache", help="folder of models keyed on the inputs")
    p.add_argument("--preset", default="fast", choices=["fast", "paper", "tiny"])
    p.add_argument("--seed", type=non_negative, default=0)
    p.add_argument("--threads", type=non_negative, default=0, help="0: all cores")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a hyperparameter of the preset (repeatable; see autodt train --list-params)")
    p.add_argument("--frames", type=frame_range,
                   help="START:END[:STEP] for animated objects (default: the scene's range)")
    p.add_argument("--copy", action="store_true", help="write the result on a copy of the target")
    p.add_argument("--mute-deformers", action="store_true",
                   help="turn off the result object's own armature and other deforming modifiers, which would "
                        "move the result again")
    p.add_argument("--no-root-motion", action="store_true")
    p.add_argument("--export", metavar="DIR",
                   help="also write the animation's frames (DIR/source/) and the result (DIR/result/) as OBJ")
    args = p.parse_args(argv)
    check_output(args.output)
    if args.source == args.target:
        raise Usage(f"--source and --target are both '{args.source}': choose two different characters")
    check_outputs(args, os.path.abspath(args.output))
    return args


def check_output(path):
    output = os.path.abspath(path)
    scene = bpy.data.filepath
    if scene and (os.path.abspath(scene) == output or (os.path.exists(output) and os.path.samefile(scene, output))):
        raise Usage(f"--output {path} is the scene file itself; the input file is never written: choose "
                    f"another path")


def parse_batch(argv):
    p = Parser(prog="batch_transfer.py --batch", description="Headless AutoDT on a whole cast")
    p.add_argument("--batch", required=True, help="the batch description (.toml or .json)")
    p.add_argument("--output", required=True, help="the .blend file to write (never the input file)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="a local Dask cluster of N 1-thread workers (default: cores)")
    where.add_argument("--scheduler", help="the address of a running dask-scheduler")
    where.add_argument("--sequential", action="store_true", help="one task at a time")
    args = p.parse_args(argv)
    check_output(args.output)
    check_outputs(args, os.path.abspath(args.output))
    return args


def check_outputs(args, output):
    """Refuses, before anything is trained, outputs that could not be written: --output a folder or in a
    file, --export a file or holding files where its subfolders go, the two the same."""
    if os.path.isdir(output):
        raise Usage(f"--output {args.output} is a folder: name the .blend file to write")
    parent = existing_folder_above(output, f"--output {args.output}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise Usage(f"--output {args.output}: cannot write into {parent}")
    if not getattr(args, "export", None):
        return
    export = os.path.abspath(args.export)
    if export == output:
        raise Usage(f"--export and --output are both {args.output}: the export is a folder beside the .blend file")
    for path in (export, os.path.join(export, "source"), os.path.join(export, "result")):
        if os.path.exists(path) and not os.path.isdir(path):
            raise Usage(f"--export {args.export}: {path} is a file, not a folder")
    existing_folder_above(export, f"--export {args.export}")


def existing_folder_above(path, option):
    """The nearest existing folder above path (where writing it creates the rest); a file there is a
    usage error naming the option."""
    parent = os.path.dirname(path)
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise Usage(f"{option}: {parent} is a file, not a folder")
    return parent


def enable_addon():
    """The add-on from the build tree (scripts/package-addon.sh) when there is one, else the installed one."""
    staged = os.environ.get("AUTODT_ADDON_DIR") or os.path.join(ROOT, "build", "addon")
    if os.path.isdir(os.path.join(staged, "autodt_blender")) and staged not in sys.path:
        sys.path.insert(0, staged)
    module = addon_utils.enable("autodt_blender", default_set=False, handle_error=lambda e: None)
    if module is None:
        raise RuntimeError("the AutoDT add-on is not available: run bash scripts/package-addon.sh "
                           "(or scripts/install-addon.sh)")
    return module


def has_animation(obj):
    if obj.animation_data and obj.animation_data.action:
        return True
    for modifier in obj.modifiers:
        if modifier.type == "ARMATURE" and modifier.object is not None:
            return True
    return bool(obj.modifiers) or (obj.parent is not None and obj.parent.type == "ARMATURE")


def has_shape_keys(obj, shapes):
    keys = obj.data.shape_keys if obj.type == "MESH" else None
    return bool(keys) and any(not kb.name.startswith(shapes.RESULT_KEY_PREFIX) for kb in keys.key_blocks)


def configure(spec, name, role, args, shapes):
    """Points a set spec at the collection or object `name`."""
    collection = bpy.data.collections.get(name)
    obj = bpy.data.objects.get(name)
    if collection is not None and obj is None:
        if role == "target":
            raise shapes.InputError(f"--target: '{name}' is a collection; the target is one mesh object (its shape "
                                    f"keys are the target set, and the result is added to it)")
        spec.kind, spec.collection = "OBJECTS", collection
        return
    if obj is None:
        raise shapes.InputError(f"--{role}: no object or collection named '{name}' in {bpy.data.filepath}")
    spec.object = obj if obj.type == "MESH" else None
    if obj.type != "MESH":
        raise shapes.InputError(f"--{role}: '{name}' is not a mesh object (it is of type {obj.type})")
    prefer_animation = role == "animation"
    if (prefer_animation and has_animation(obj)) or (not has_shape_keys(obj, shapes) and has_animation(obj)):
        spec.kind = "ANIMATION"
        if args.frames:
            spec.use_scene_range = False
            spec.frame_start, spec.frame_end, spec.frame_step = args.frames
    else:
        spec.kind = "SHAPE_KEYS"


class ProgressPrinter:
    """Prints a training job's events: a line per stage, per message and at most one a second."""

    def __init__(self, status):
        self.status = status  # the job's JobStatus, which has applied the event when this sees it
        self.stage, self.last, self.message = None, 0.0, ""

    def __call__(self, event):
        from autodt_blender import progress_text
        if event.get("event") != "progress":
            return
        now = time.monotonic()
        stage_changed = event["stage"] != self.stage
        done = event["total"] and event["iteration"] >= event["total"]
        if event.get("message") and event["message"] != self.message:
            self.message = event["message"]
            print(f"autodt: {event['stage']}: {event['message']}", flush=True)
        if not (stage_changed or done or now - self.last >= 1.0):
            return
        self.stage, self.last = event["stage"], now
        losses = " ".join(f"{k}={v:.4g}" for k, v in sorted(event["losses"].items()))
        print(f"autodt: [{event['stage']}] {progress_text.summary(self.status)} {losses}", flush=True)


class Interrupts:
    """Ctrl-C while training: the first cancels the job (the worker stops at its next iteration), a
    second stops the worker at once. Blender's own handler in background mode would only set a break
    flag on the first and exit on the second, leaving the worker and its job folder behind."""

    def __init__(self):
        self.count = 0
        self.job = None
        signal.signal(signal.SIGINT, self._handle)

    def _handle(self, signum, frame):
        self.count += 1
        if self.job is not None:
            if self.count == 1:
                print("batch_transfer: cancelling training (Ctrl-C again to stop at once)", file=sys.stderr, flush=True)
                self.job.cancel()
            else:
                self.job.kill()
        elif self.count == 1:
            raise KeyboardInterrupt
        # A later one with no job running comes while the first's cancel unwinds to the exit: raised
        # again, it could escape main()'s handler, and Blender exits 0 (test_two_ctrl_c_stop_at_once).


def train(plan, interrupts):
    """Trains the plan's model in the add-on's worker process, as the panel does (LFD rendering does not
    work inside Blender's process), waiting for it and printing its progress."""
    from autodt_blender.core.shapes import InputError

    job = plan.start()
    job.on_event = ProgressPrinter(job.status)  # poll() is what calls it: no event is missed
    interrupts.job = job
    try:
        status = job.wait(interval=0.1)
    finally:
        if not job.finished:
            job.kill()
        interrupts.job = None
    if status.state == "cancelled" or interrupts.count:
        raise KeyboardInterrupt
    if status.state != "done":
        raise InputError(status.error or f"training {status.state}")


def run(argv, interrupts):
    if "--batch" in argv:
        return run_batch(argv)
    args = parse(argv)
    addon = enable_addon()
    from autodt_blender import native, pipeline, scene_io
    from autodt_blender.core import deformers, shapes

    native.load()
    settings = bpy.context.scene.autodt
    settings.preset, settings.seed, settings.threads = args.preset, args.seed, args.threads
    settings.hyper = " ".join(args.set)
    settings.root_motion = not args.no_root_motion
    settings.result_mode = "COPY" if args.copy else "TARGET"
    configure(settings.source, args.source, "source", args, shapes)
    configure(settings.target, args.target, "target", args, shapes)
    configure(settings.animation, args.animation, "animation", args, shapes)
    settings.target.kind = "SHAPE_KEYS"
    settings.result_object = bpy.data.objects[args.target]
    if args.cache:
        settings.models_dir = os.path.abspath(args.cache)

    plan = pipeline.model_for(settings, bpy.context, folder=args.model)
    if plan.ready:
        print(f"autodt: using the trained model {plan.folder}", flush=True)
    else:
        source, target = plan.source, plan.target
        for line in pipeline.pose_warnings(settings, source, target, plan.options):
            print(f"batch_transfer: warning: {line}", file=sys.stderr, flush=True)
        print(f"autodt: training {len(source)} source shapes ({source.vertex_count} vertices) and "
              f"{len(target)} target shapes ({target.vertex_count} vertices), preset {args.preset}, into "
              f"{plan.folder}", flush=True)
        started = time.monotonic()
        train(plan, interrupts)
        print(f"autodt: trained in {time.monotonic() - started:.1f} s", flush=True)

    obj, names = pipeline.transfer(settings, bpy.context, plan.folder,
                                   progress=lambda text: print(f"autodt: {text}", flush=True))
    moving = scene_io.moving_modifiers(obj)
    if moving and args.mute_deformers:
        scene_io.mute_modifiers(obj, moving)
        print(f"autodt: turned off {', '.join(repr(n) for n in moving)} on '{obj.name}'", flush=True)
    elif moving:
        print(f"batch_transfer: warning: '{obj.name}' has {deformers.describe(scene_io.modifier_stack(obj), moving)}, "
              f"which moves the result again; --mute-deformers turns {'it' if len(moving) == 1 else 'them'} off",
              file=sys.stderr, flush=True)
    save(args.output, (args.export, lambda folder: export(folder, settings, obj, names, native)) if args.export else None)
    if args.export:
        print(f"autodt: exported {len(names)} source and result frames to {args.export}", flush=True)
    print(f"autodt: wrote {len(names)} shape keys to '{obj.name}'; saved {os.path.abspath(args.output)}", flush=True)
    del addon
    return EXIT_OK


def run_batch(argv):
    """--batch: the cast's scene sets written out, the batch run by scripts/autodt_batch.py in the
    add-on's worker Python (Dask needs a real interpreter, which Blender's is not), the results
    written back into the scene and saved."""
    args = parse_batch(argv)
    enable_addon()
    from autodt_blender import batch_scene, native
    from autodt_blender.core import worker_process
    from autodt_blender.core.batch import description, plan

    m = native.load()
    try:
        batch = description.load(args.batch)
    except description.BatchError as error:
        raise Usage(str(error)) from None
    from autodt_blender.core.shapes import InputError
    try:
        exported, frames = batch_scene.export_scene_sets(batch, bpy.context)
    except InputError as error:
        raise Usage(f"{batch.path}: {error}") from None
    if frames:
        print(f"autodt: wrote {len(frames)} sets of the scene under {os.path.join(batch.results, 'sets')}", flush=True)
    handed = os.path.join(batch.results, "sets", "batch.json")
    os.makedirs(os.path.dirname(handed), exist_ok=True)
    with open(handed, "w", encoding="utf-8") as f:
        json.dump(description.to_data(exported), f, indent=1)
    python = os.environ.get("AUTODT_PYTHON") or worker_process.find_python()
    if not python:
        raise RuntimeError("no Python of Blender's version to run the batch in: set AUTODT_PYTHON")
    where = (["--workers", str(args.workers)] if args.workers else ["--scheduler", args.scheduler] if args.scheduler
             else ["--sequential"] if args.sequential else [])
    process = subprocess.Popen([python, os.path.join(ROOT, "scripts", "autodt_batch.py"), handed, *where])
    try:
        code = process.wait()
    finally:
        if process.poll() is None:
            process.terminate()
            process.wait()
    if code == EXIT_USAGE:
        return EXIT_USAGE
    for line in batch_scene.write_results(batch, plan.make_plan(exported, m.resolve_options, cli=""), frames,
                                          bpy.context):
        print(f"autodt: {line}", flush=True)
    save(args.output)
    print(f"autodt: saved {os.path.abspath(args.output)}", flush=True)
    return code


def save(path, export_to=None):
    """Saves a copy of the scene as path, and with export_to (FOLDER, WRITE) the folder WRITE(staged)
    fills; both are written beside their places first and moved in only when both were written, so a
    failure leaves neither (nor a half export)."""
    output = os.path.abspath(path)
    os.makedirs(os.path.dirname(output), exist_ok=True)
    tmp = f"{output}.tmp-{os.getpid()}.blend"
    staged_export = f"{os.path.abspath(export_to[0])}.tmp-{os.getpid()}" if export_to else None
    try:
        bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True, compress=True)
        if not os.path.isfile(tmp):
            raise OSError(f"Blender could not write {output}")
        if staged_export:
            export_to[1](staged_export)
            move_export(staged_export, os.path.abspath(export_to[0]))
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
        if staged_export:
            shutil.rmtree(staged_export, ignore_errors=True)


def export(folder, settings, obj, names, native):
    """Writes the animation frames and the result keys as numbered OBJ files (for contact sheets) into
    folder/source/ and folder/result/."""
    from autodt_blender import scene_io
    from autodt_blender.core.shapes import triangulate
    animation = scene_io.read_set(settings.animation, "animation", bpy.context)
    m = native.load()
    frames = animation.frames or list(range(1, len(animation) + 1))
    faces = triangulate(scene_io.polygons(obj.data))
    for sub in ("source", "result"):
        os.makedirs(os.path.join(folder, sub), exist_ok=True)
    for frame, shape, name in zip(frames, animation.shapes, names):
        m.write_obj(os.path.join(folder, "source", f"{frame:04d}.obj"), shape, animation.faces)
        coords = scene_io.coordinates(obj.data.shape_keys.key_blocks[name].data)
        m.write_obj(os.path.join(folder, "result", f"{frame:04d}.obj"), coords, faces)


def move_export(staged, folder):
    """Moves a written export into place: whole when the folder is new, else file by file (files of other
    names there are kept)."""
    if not os.path.exists(folder):
        os.rename(staged, folder)
        return
    for sub in ("source", "result"):
        os.makedirs(os.path.join(folder, sub), exist_ok=True)
        for name in sorted(os.listdir(os.path.join(staged, sub))):
            os.replace(os.path.join(staged, sub, name), os.path.join(folder, sub, name))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    interrupts = Interrupts()
    try:
        code = run(argv, interrupts)
    except Usage as error:
        print(f"batch_transfer: {error}", file=sys.stderr)
        code = EXIT_USAGE
    except KeyboardInterrupt:
        print("batch_transfer: cancelled; nothing was written", file=sys.stderr)
        code = EXIT_FAILED
    except Exception as error:  # noqa: B902 - every failure ends with exit status 1 (2: a bad --set)
        if isinstance(error, _user_error_types()):
            print(f"batch_transfer: {error}", file=sys.stderr)
        else:
            traceback.print_exc()
        code = EXIT_USAGE if _is_usage_error(error) else EXIT_FAILED
    # The outcome is decided: a Ctrl-C arriving now (the second of two) must not cut the exit short.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.stdout.flush()
    sys.stderr.flush()
    if code:
        # Blender would otherwise go on and exit with status 0; os._exit skips its cleanup, so remove its
        # session's temporary folder here.
        shutil.rmtree(bpy.app.tempdir, ignore_errors=True)
        os._exit(code)


def _is_usage_error(error):
    module = sys.modules.get("autodt_blender.autodt")
    return module is not None and isinstance(error, module.UsageError)


def _user_error_types():
    types = [RuntimeError, OSError]
    try:
        from autodt_blender import native
        from autodt_blender.core import shapes
        types += [shapes.InputError, native.NativeUnavailable]
        types += list(native.errors())
    except Exception:  # noqa: B902 - the add-on itself failed to load: RuntimeError covers it
        pass
    return tuple(types)


main()
