"""Batches: many characters, many animations (issue 24).

A batch description (description.py) names a cast of characters, the pairs wanted and the
animations of each source; the planner (plan.py) turns it into tasks, one training per pair and one
transfer per (pair, animation); the runner (runner.py) executes them one at a time or on Dask
(executors.py), each task running the `autodt` CLI in a subprocess (tasks.py). Blender-free and
independent of the native module, so that Dask workers need only this package and the CLI.
"""
