"""Batches on a local Dask cluster of 2 workers, against the same batch run one task at a time: the
same models and results byte for byte, also for a training whose worker was killed mid-training
(resumed on a worker after its saved stages), a bad set reported with its one line while the rest of
a batch of three goes on, and a restarted batch doing only what is missing. One cluster run checks
all of it: each training costs seconds, and the suite must stay quick."""

import json
import os
import shutil
import signal
import time
import unittest

import batch_data
from batch_data import run_batch, start_batch, write_batch

from autodt_blender.core.batch import identity, progress  # noqa: E402

WORK = os.path.join(batch_data.BUILD, "batch_tests", "cluster")
THREE = '[[pairs]]\nsource = "tube"\ntargets = "all"\n[[pairs]]\nsource = "bar"\ntarget = "tube"\n'
CAST = ("tube", "bar", "broken")
MODELS = {"tube->bar": "tube-to-bar", "bar->tube": "bar-to-tube"}


def model_folder(batch_folder, prefix):
    (name,) = [n for n in os.listdir(os.path.join(batch_folder, "models"))
               if n.startswith(prefix + "-tiny-") and not n.endswith(".lock")]
    return os.path.join(batch_folder, "models", name)


class Cluster(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        cls.sequential = os.path.join(WORK, "sequential")
        batch = write_batch(cls.sequential, THREE, characters=CAST)
        cls.sequential_run = run_batch(batch, "--sequential")

    def check_batch_of_three(self, run, folder):
        code, out, err = run
        self.assertEqual(code, 1, out + err)  # one pair failed
        errors = [line for line in out.splitlines() if line.startswith("error: ")]
        self.assertEqual(len(errors), 1, out)
        self.assertIn("error: tube->broken: autodt train: ", errors[0])
        self.assertIn("broken/005.obj has 746 vertices", errors[0])
        self.assertIn("tube->broken/swim: not run: the training of tube->broken failed", out)
        self.assertIn("batch: 4 of 6 tasks succeeded", out)
        for line in out.splitlines():
            if line.startswith("| tube->bar ") or line.startswith("| bar->tube "):
                cells = [c.strip() for c in line.strip("|").split("|")]
                self.assertEqual(cells[3:], ["1/1", "8", "-"], line)
        for pair in ("tube-to-bar", "bar-to-tube"):
            self.assertEqual(len(os.listdir(os.path.join(folder, "results", pair, "swim"))), 8)
        self.assertFalse(os.path.exists(os.path.join(folder, "results", "tube-to-broken", "swim")))

    def test_sequential_batch_of_three(self):
        self.check_batch_of_three(self.sequential_run, self.sequential)

    def test_two_workers_one_killed_give_the_sequential_results(self):
        folder = os.path.join(WORK, "two-workers")
        batch = write_batch(folder, THREE, characters=CAST)
        process = start_batch(batch, "--workers", "2")
        killed = kill_worker_training(os.path.join(folder, "results", ".progress"), "tube->bar", process)
        out, err = process.communicate(timeout=600)
        self.assertIsNotNone(killed, "the training ended before it could be killed:\n" + out + err)
        self.assertIn("on a local cluster of 2 workers x 1 thread", out)
        self.check_batch_of_three((process.returncode, out, err), folder)
        # The killed worker's training ran again on a worker, after the stages it had saved.
        self.assertIn("tube->bar: resumed and trained", out)
        with open(os.path.join(folder, "results", "tube-to-bar", "training.json")) as f:
            record = json.load(f)
        self.assertTrue(record["resumed"])
        self.assertNotIn("vae_source", record["stages_run"])
        for prefix in MODELS.values():
            self.assertEqual(identity.model_differences(model_folder(folder, prefix),
                                                        model_folder(self.sequential, prefix)), [])
        self.assertEqual(identity.results_differences(os.path.join(folder, "results"),
                                                      os.path.join(self.sequential, "results")), [])

        # Stopped and started again: only the missing transfer, and the failed training, run again.
        shutil.rmtree(os.path.join(folder, "results", "bar-to-tube", "swim"))
        code, out, err = run_batch(batch, "--plan")
        self.assertIn("to do: 1 of 3 trainings, 2 of 3 transfers", out)
        code, out, err = run_batch(batch, "--sequential")
        self.assertEqual(code, 1, out + err)
        self.assertIn("to do: 1 trainings, 2 transfers", out)
        rows = {line.split("|")[1].strip(): [c.strip() for c in line.strip("|").split("|")]
                for line in out.splitlines() if line.startswith("| ")}
        self.assertTrue(rows["tube->bar"][2].endswith("(earlier)"), out)
        self.assertTrue(rows["bar->tube"][2].endswith("(earlier)"), out)
        self.assertEqual(rows["bar->tube"][3:5], ["1/1", "8"])
        self.assertEqual(identity.results_differences(os.path.join(folder, "results"),
                                                      os.path.join(self.sequential, "results")), [])


def kill_worker_training(progress_dir, task_id, process):
    """SIGKILLs the worker process running task_id's training once its VAEs are saved (so that the
    retry has stages to resume); returns the progress it had, or None when it ended first."""
    deadline = time.monotonic() + 300
    while process.poll() is None and time.monotonic() < deadline:
        state = progress.read(progress_dir, task_id)
        if state and state["state"] == "running" and state["stage"] in ("simnet", "cyclegan", "choice"):
            os.kill(state["pid"], signal.SIGKILL)
            return state
        time.sleep(0.02)
    return None


if __name__ == "__main__":
    unittest.main()
