#!/usr/bin/python3
"""Runs a batch: many characters, many animations, on Dask (see README, "Batches on a farm").

    /usr/bin/python3 scripts/autodt_batch.py BATCH.toml [--workers N | --scheduler ADDRESS | --sequential]
                                             [--plan]

BATCH.toml (or .json) names the characters, the pairs and the animations
(addon/autodt_blender/core/batch/description.py documents every key). One training per pair and one
transfer per (pair, animation) run as tasks: by default on a local Dask cluster of one 1-thread
worker per core (--workers N, or [cluster] in the file), on a farm's scheduler with --scheduler, or
one at a time in this process with --sequential. Only what is missing runs: a trained model is
reused (the add-on's model cache key), a half-trained one resumed, a transfer done for the same
model and animation kept. --plan prints the tasks and what is done, and runs nothing.
Exit status: 0 every task succeeded, 1 some failed (each named with its one-line error; the others
ran), 2 a description that cannot run (one line naming the file and the key).
"""

import argparse
import os
import shutil
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.environ.get("AUTODT_BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from autodt_blender.core.batch import description, executors, plan, runner, summary  # noqa: E402

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class Usage(Exception):
    pass


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise Usage(message)


def parse(argv):
    p = Parser(prog="autodt_batch.py", description="Run a batch of trainings and transfers on Dask")
    p.add_argument("batch", help="the batch description (.toml or .json)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="a local cluster of N 1-thread workers (default: cores)")
    where.add_argument("--scheduler", help="the address of a running dask-scheduler (tcp://HOST:8786)")
    where.add_argument("--sequential", action="store_true", help="one task at a time in this process")
    p.add_argument("--plan", action="store_true", help="print the tasks and what is done; run nothing")
    args = p.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        raise Usage(f"--workers must be at least 1, got {args.workers}")
    return args


def native_module():
    """The Python module, for resolving the training options as every other autodt front end does."""
    sys.path.insert(0, os.path.join(BUILD, "python"))
    try:
        import autodt
    except ImportError as error:
        raise RuntimeError(f"the autodt Python module is not built in {BUILD}/python ({error}): run "
                           f"bash scripts/build.sh") from None
    return autodt


def find_cli(batch):
    """The autodt the tasks run: the description's, else $AUTODT_CLI, else the build's, else PATH."""
    for candidate in (batch.autodt, os.environ.get("AUTODT_CLI", ""), os.path.join(BUILD, "bin", "autodt")):
        if candidate:
            found = shutil.which(candidate)
            if found:
                return os.path.abspath(found)
            if candidate == batch.autodt:
                raise description.BatchError(f"{batch.path}: autodt: no executable '{candidate}'")
    found = shutil.which("autodt")
    if not found:
        raise RuntimeError("no autodt CLI: build it (bash scripts/build.sh), put it on PATH or set AUTODT_CLI")
    return found


def make_executor(args, batch):
    if args.sequential:
        return executors.Sequential()
    missing = executors.dask_available()
    if missing:
        raise RuntimeError(f"{missing}; or run with --sequential")
    scheduler = args.scheduler or ("" if args.workers else batch.scheduler)
    return executors.Dask(workers=args.workers or batch.workers, scheduler=scheduler)


def print_plan(the_plan):
    trainings, transfers = runner.pending(the_plan)
    for task in the_plan.trainings:
        print(f"train    {task.id:30} {'to do' if task in trainings else 'done'}  {task.model}")
    for task in the_plan.transfers:
        print(f"transfer {task.id:30} {'to do' if task in transfers else 'done'}  {task.output}")
    print(f"to do: {len(trainings)} of {len(the_plan.trainings)} trainings, {len(transfers)} of "
          f"{len(the_plan.transfers)} transfers")


def run(argv):
    args = parse(argv)
    batch = description.load(args.batch)
    autodt = native_module()
    sets = sum(1 + len(c.animations) for c in batch.characters.values())
    print(f"batch: {args.batch}: {len(batch.characters)} characters, {len(batch.pairs)} pairs; reading the {sets} "
          f"sets' files for their keys", flush=True)
    try:
        the_plan = plan.make_plan(batch, autodt.resolve_options, find_cli(batch))
    except autodt.UsageError as error:
        raise description.BatchError(f"{batch.path}: training: {error}") from None
    if args.plan:
        print_plan(the_plan)
        return EXIT_OK
    executor = make_executor(args, batch)
    try:
        outcomes = runner.run(the_plan, executor, say=lambda line: print(line, flush=True))
    finally:
        executor.close()
    print(summary.table(the_plan, outcomes), flush=True)
    failed = summary.failed(outcomes)
    print(f"batch: {len(outcomes) - len(failed)} of {len(outcomes)} tasks succeeded; results in "
          f"{batch.results}, models in {batch.models}", flush=True)
    return EXIT_FAILED if failed else EXIT_OK


def main():
    try:
        return run(sys.argv[1:])
    except (Usage, description.BatchError) as error:
        print(f"autodt_batch: {error}", file=sys.stderr)
        return EXIT_USAGE
    except (RuntimeError, OSError) as error:
        print(f"autodt_batch: {error}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("autodt_batch: stopped; what finished is kept, run again to do the rest", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
