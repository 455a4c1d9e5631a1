"""The training worker as the add-on starts it (a Python of Blender's version, or Blender itself in
background mode when there is none): it imports the add-on's native module outside Blender's process
and reports a failure as one message; the job folder is removed and its log kept where asked."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import helpers  # noqa: E402

helpers.enable_addon()
from autodt_blender import pipeline  # noqa: E402
from autodt_blender.core import job_folder, worker_process  # noqa: E402

from test_core import data  # noqa: E402


def broken_job():
    folder = helpers.temp_dir()
    job_folder.write_job(folder, data("source set", 2), data("target set", 2), os.path.join(folder, "model"), {})
    os.remove(os.path.join(folder, "target.npy"))
    return folder


class Worker(unittest.TestCase):
    def run_worker(self, python):
        saved = pipeline.use_python(python)
        try:
            command, env = pipeline.worker_command()
        finally:
            pipeline.use_python(saved)
        folder = broken_job()
        keep = os.path.join(helpers.temp_dir(), "worker.log")
        status = worker_process.WorkerJob(folder, command, env, keep_log=keep).wait(timeout=120)
        self.assertEqual(status.state, "failed")
        self.assertRegex(status.error, f"^cannot read training job {folder}: .*target.npy")
        self.assertFalse(os.path.exists(folder))
        return command

    def test_python_worker(self):
        command = self.run_worker(worker_process.find_python())
        self.assertEqual(command[1:], ["-s", "-m", "autodt_blender.worker"])

    def test_blender_worker_when_no_python_matches(self):
        command = self.run_worker("")
        self.assertEqual(command[0], helpers.BLENDER)
        self.assertIn("--background", command)


helpers.run(Worker)
