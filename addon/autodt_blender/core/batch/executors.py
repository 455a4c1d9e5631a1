"""Where tasks run: one at a time in this process (Sequential), or on Dask distributed (Dask: a local
cluster of 1-thread workers, or a farm's scheduler). Both take submit(fn, *args) where an argument
may be a future of the same executor (a transfer's training), and give futures with done() and
result()."""

import concurrent.futures
import logging
import os
import sys


class Sequential:
    """Tasks one after another, in submission order, in a thread of this process (so the runner's
    loop can show progress meanwhile). A training is submitted before its transfers, so a future
    argument is always finished when its task starts."""

    description = "one task at a time"

    def __init__(self):
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)

    def submit(self, fn, *args):
        return self.pool.submit(_resolved, fn, *args)

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


def _resolved(fn, *args):
    return fn(*[a.result() if isinstance(a, concurrent.futures.Future) else a for a in args])


class Dask:
    """Tasks on Dask. workers > 0 starts a local cluster of that many worker processes, one thread
    each (a task's CLI has its own thread count); scheduler connects to a running one instead. A
    worker lost mid-task (its process killed, its host gone) has its task run again on another
    (the scheduler's allowed-failures, 3 by default); a task's own error is never retried."""

    def __init__(self, workers=0, scheduler=""):
        # Imported here: the sequential runner and the planner need no Dask.
        import distributed
        self.cluster = None
        if scheduler:
            self.client = distributed.Client(scheduler)
            self.description = f"the scheduler at {scheduler}"
        else:
            workers = workers or os.cpu_count() or 1
            # The workers import this package: give them the path it was imported from.
            package_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
            os.environ["PYTHONPATH"] = os.pathsep.join([package_root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
            self.cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                    dashboard_address=None, silence_logs=logging.ERROR)
            self.client = distributed.Client(self.cluster)
            self.description = f"a local cluster of {workers} worker{'s' if workers > 1 else ''} x 1 thread"

    def submit(self, fn, *args):
        # pure=False: a task run again (a restarted batch) is a new task, never a cached result.
        return self.client.submit(fn, *args, pure=False, key=f"{fn.__name__}-{_name(args[0])}-{os.urandom(4).hex()}")

    def worker_count(self):
        return len(self.client.scheduler_info().get("workers", {}))

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _name(task):
    return getattr(task, "id", "task").replace("/", "--").replace("->", "-to-")


def dask_available():
    """None when distributed imports, else the one line saying what to install."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return (f"Dask distributed is not installed for {sys.executable} (Debian: apt-get install "
                f"python3-distributed; bash scripts/install-deps.sh does it)")
    return None
