"""Runs a Plan on an executor: submits what is not done (a transfer after its training), shows
progress while tasks run, and returns every task's outcome for the summary."""

import os
import time

from . import plan as plans
from . import progress
from .tasks import run_training, run_transfer

#: Seconds between two progress lines while nothing finishes.
STATUS_INTERVAL_S = 10.0


def progress_dir(plan):
    return os.path.join(plan.description.results, ".progress")


def pending(plan):
    """(trainings to run, transfers to run): the tasks whose results are not there yet."""
    return ([t for t in plan.trainings if plans.training_done(t) is None],
            [t for t in plan.transfers if plans.transfer_done(t) is None])


def run(plan, executor, say=print, poll_s=0.25):
    """Executes what is missing of the plan; returns {task id: outcome dict} for every task (those done
    earlier with "earlier": True). say(line) gets the progress lines."""
    folder = progress_dir(plan)
    progress.clear(folder)
    outcomes, futures = {}, {}
    trainings, transfers = pending(plan)
    for task in plan.trainings:
        record = plans.training_done(task)
        if record is not None:
            outcomes[task.id] = dict(record, earlier=True)
    for task in plan.transfers:
        record = plans.transfer_done(task)
        if record is not None:
            outcomes[task.id] = dict(record, earlier=True)
    total = len(trainings) + len(transfers)
    say(f"batch: {len(plan.trainings)} pairs, {len(plan.transfers)} transfers; to do: {len(trainings)} "
        f"trainings, {len(transfers)} transfers, on {executor.description}")
    for task in trainings:
        futures[task.id] = executor.submit(run_training, task, folder)
    for task in transfers:
        training = futures.get(task.pair) or outcomes[task.pair]
        futures[task.id] = executor.submit(run_transfer, task, training, folder)
    started, last_status = time.monotonic(), time.monotonic()
    while futures:
        finished = [task_id for task_id, future in futures.items() if future.done()]
        for task_id in finished:
            outcome = _outcome(task_id, futures.pop(task_id))
            outcomes[task_id] = outcome
            say(_finished_line(outcome, total - len(futures), total))
        if futures and time.monotonic() - last_status >= STATUS_INTERVAL_S:
            say(_status_line(folder, futures, total, time.monotonic() - started))
            last_status = time.monotonic()
        if futures and not finished:
            time.sleep(poll_s)
    return outcomes


def _outcome(task_id, future):
    try:
        return future.result()
    except Exception as error:  # noqa: B902 - a lost task (KilledWorker, a crash) is an outcome too
        return {"id": task_id, "ok": False, "error": f"{type(error).__name__}: {error}".splitlines()[0]}


def _finished_line(outcome, done, total):
    head = f"batch: [{done}/{total}] {outcome['id']}"
    if outcome.get("skipped"):
        return f"{head}: {outcome['error']}"
    if not outcome["ok"]:
        return f"{head}: FAILED: {outcome['error']}"
    if "frames" in outcome:
        return f"{head}: {outcome['frames']} frames ({outcome['method']}) in {outcome['seconds']:.1f} s"
    how = "resumed and trained" if outcome.get("resumed") and outcome.get("stages_run") else \
        "found trained" if not outcome.get("stages_run") else "trained"
    return f"{head}: {how} in {outcome['seconds']:.1f} s, transfer method {outcome['method'] or '?'}"


def _status_line(folder, futures, total, elapsed):
    running = [state for state in (progress.read(folder, task_id) for task_id in futures)
               if state and state.get("state") == "running"]
    line = f"batch: {total - len(futures)}/{total} done after {elapsed:.0f} s, {len(running)} running"
    return line + (": " + "; ".join(progress.describe(s) for s in running) if running else "")
