"""The batch description, the plan and the summary, without a cluster and without training: what a
description may say and the one line each mistake gets, the tasks and folders it plans, what counts
as done, and the summary table."""

import json
import os
import shutil
import tempfile
import unittest

import batch_data
from batch_data import run_batch, write_batch

import autodt  # noqa: E402  (batch_data puts the build's module on the path)
from autodt_blender.core import cache  # noqa: E402
from autodt_blender.core.batch import description, plan, summary  # noqa: E402

WORK = tempfile.mkdtemp(prefix="autodt-batch-plan-")


def tearDownModule():
    shutil.rmtree(WORK, ignore_errors=True)


def write(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def make_plan(path):
    return plan.make_plan(description.load(path), autodt.resolve_options, batch_data.CLI)


class Description(unittest.TestCase):
    def setUp(self):
        self.pair = batch_data.bars()

    def cast(self, pairs, training=""):
        return (f"{training}\n[characters.tube]\nexamples = \"{self.pair}/source_train\"\n"
                f"animations = {{ swim = \"{self.pair}/source_test\", last = \"{self.pair}/source_test/007.obj\" }}\n"
                f"[characters.bar]\nexamples = \"{self.pair}/target_train\"\nrest = \"000.obj\"\n"
                f"[characters.box]\nexamples = \"{self.pair}/target_train\"\n{pairs}")

    def error(self, text, name="bad.toml"):
        path = write(name, text)
        with self.assertRaises(description.BatchError) as caught:
            description.load(path)
        message = str(caught.exception)
        self.assertNotIn("\n", message)
        self.assertTrue(message.startswith(path + ": "), message)
        return message

    def test_targets_all_and_defaults(self):
        d = description.load(write("all.toml", self.cast('[[pairs]]\nsource = "tube"\ntargets = "all"\n'
                                                         '[[pairs]]\nsource = "tube"\ntarget = "bar"\n')))
        self.assertEqual(d.pairs, [("tube", "bar"), ("tube", "box")])  # the repeat once
        self.assertEqual(d.models, os.path.join(WORK, "models"))
        self.assertEqual(d.results, os.path.join(WORK, "results"))
        self.assertEqual((d.training.preset, d.training.seed, d.training.threads), ("fast", 0, 1))
        self.assertEqual(list(d.characters["tube"].animations), ["swim", "last"])
        self.assertEqual(d.characters["bar"].rest, "000.obj")

    def test_json_reads_as_toml(self):
        toml = description.load(write("same.toml", self.cast('[[pairs]]\nsource = "tube"\ntargets = ["bar", "box"]\n',
                                                             '[training]\npreset = "tiny"\nset = { "gan.iterations" = 5 }')))
        data = {"training": {"preset": "tiny", "set": {"gan.iterations": 5}},
                "characters": {"tube": {"examples": f"{self.pair}/source_train",
                                        "animations": {"swim": f"{self.pair}/source_test",
                                                       "last": f"{self.pair}/source_test/007.obj"}},
                               "bar": {"examples": f"{self.pair}/target_train", "rest": "000.obj"},
                               "box": {"examples": f"{self.pair}/target_train"}},
                "pairs": [{"source": "tube", "targets": ["bar", "box"]}]}
        parsed = description.load(write("same.json", json.dumps(data)))
        self.assertEqual(parsed.pairs, toml.pairs)
        self.assertEqual(parsed.characters, toml.characters)
        self.assertEqual(parsed.training, toml.training)

    def test_mistakes_are_one_line_naming_the_key(self):
        pairs = '[[pairs]]\nsource = "tube"\ntarget = "bar"\n'
        self.assertIn("not valid TOML", self.error("[characters.tube\nexamples = 1"))
        self.assertIn("a .toml or .json file", self.error(pairs, name="bad.yaml"))
        self.assertIn("not valid JSON", self.error("{", name="bad.json"))
        self.assertIn("modles: unknown key", self.error(self.cast(pairs) + 'modles = "m"\n'))
        self.assertIn("characters.tube.example: unknown key",
                      self.error(f'[characters.tube]\nexample = "{self.pair}/source_train"\n' + pairs))
        self.assertIn("characters.tube.examples: no such folder or mesh file 'nowhere'",
                      self.error('[characters.tube]\nexamples = "nowhere"\n' + pairs))
        self.assertIn("characters.bar.rest: no file '999.obj'", self.error(self.cast(pairs).replace('"000.obj"', '"999.obj"')))
        self.assertIn("pairs[0].target: no character 'cat'", self.error(self.cast(pairs.replace('"bar"', '"cat"'))))
        self.assertIn("'tube' is both the source and a target", self.error(self.cast(pairs.replace('"bar"', '"tube"'))))
        self.assertIn("no pairs", self.error(self.cast("")))
        self.assertIn("training.preset: expected one of fast, paper, tiny, got 'quick'",
                      self.error(self.cast(pairs, '[training]\npreset = "quick"')))
        self.assertIn("training.threads: expected 1 to 256, got 0", self.error(self.cast(pairs, "[training]\nthreads = 0")))
        self.assertIn("training.set.seed: 'seed' is a key of [training] itself",
                      self.error(self.cast(pairs, "[training]\nset = { seed = 3 }")))
        self.assertIn("only an object's animation has frames",
                      self.error(self.cast(pairs).replace(f'swim = "{self.pair}/source_test"',
                                                          'swim = { collection = "Tubes", frames = "1:4" }')))

    def test_scene_sets(self):
        d = description.load(write("scene.toml", '[characters.tube]\nexamples = { object = "Tube" }\n'
                                                  'animations = { crawl = { object = "Tube", frames = "1:48:2" } }\n'
                                                  '[characters.bar]\nexamples = { collection = "Bars" }\n'
                                                  '[[pairs]]\nsource = "tube"\ntarget = "bar"\n'))
        crawl = d.characters["tube"].animations["crawl"]
        self.assertEqual((crawl.object, crawl.frames, crawl.in_scene), ("Tube", (1, 48, 2), True))
        self.assertEqual(d.characters["bar"].examples.collection, "Bars")
        with self.assertRaises(description.BatchError) as caught:
            plan.make_plan(d, autodt.resolve_options, batch_data.CLI)
        self.assertIn("scene.toml: characters.tube.examples: object 'Tube' is a set of a .blend: run this "
                      "description in Blender", str(caught.exception))


class Planning(unittest.TestCase):
    def test_tasks_folders_and_keys(self):
        path = write_batch(os.path.join(WORK, "plan"), '[[pairs]]\nsource = "tube"\ntargets = "all"\n'
                                                       '[[pairs]]\nsource = "bar"\ntarget = "tube"\n')
        p = make_plan(path)
        self.assertEqual([t.id for t in p.trainings], ["tube->bar", "bar->tube"])
        self.assertEqual([t.id for t in p.transfers], ["tube->bar/swim", "bar->tube/swim"])
        self.assertEqual([t.id for t in p.transfers_of("bar->tube")], ["bar->tube/swim"])
        train = p.trainings[0]
        # The add-on's cache folder: the same sets and resolved options, the same folder.
        self.assertEqual(os.path.basename(train.model), f"tube-to-bar-tiny-{train.key[:12]}")
        self.assertEqual(train.key, cache.model_key(plan.SetDigest(plan.set_digest(f"{batch_data.bars()}/source_train"), 0),
                                                    plan.SetDigest(plan.set_digest(f"{batch_data.bars()}/target_train"), 0),
                                                    autodt.resolve_options({"preset": "tiny", "seed": 1, "threads": 1,
                                                                            "vae.iterations": 20, "simnet.iterations": 10,
                                                                            "simnet.iterations2": 5, "gan.iterations": 5})))
        self.assertIn("--set", train.train_args)
        self.assertEqual(make_plan(path).trainings[0].key, train.key)  # planning again: the same
        other = write_batch(os.path.join(WORK, "plan-seed"), '[[pairs]]\nsource = "tube"\ntarget = "bar"\n')
        with open(other) as f:
            text = f.read().replace("seed = 1", "seed = 2")
        with open(other, "w") as f:
            f.write(text)
        self.assertNotEqual(make_plan(other).trainings[0].key, train.key)

    def test_done_means_this_model_and_this_animation(self):
        folder = os.path.join(WORK, "done")
        path = write_batch(folder, '[[pairs]]\nsource = "tube"\ntarget = "bar"\n')
        p = make_plan(path)
        train, transfer = p.trainings[0], p.transfers[0]
        self.assertIsNone(plan.training_done(train))
        os.makedirs(train.model)
        with open(os.path.join(train.model, "manifest.json"), "w") as f:
            f.write("{}")
        os.makedirs(os.path.dirname(train.record), exist_ok=True)
        with open(train.record, "w") as f:
            json.dump({"key": train.key}, f)
        self.assertIsNotNone(plan.training_done(train))
        os.makedirs(transfer.output)
        with open(transfer.record, "w") as f:
            json.dump({"model_key": transfer.model_key, "digest": transfer.digest}, f)
        self.assertIsNotNone(plan.transfer_done(transfer))
        with open(transfer.record, "w") as f:
            json.dump({"model_key": transfer.model_key, "digest": "another animation"}, f)
        self.assertIsNone(plan.transfer_done(transfer))
        with open(train.record, "w") as f:
            f.write("{damaged")
        self.assertIsNone(plan.training_done(train))

    def test_set_digest_follows_names_and_bytes(self):
        folder = os.path.join(WORK, "digest")
        shutil.copytree(os.path.join(batch_data.bars(), "source_test"), folder)
        before = plan.set_digest(folder)
        self.assertEqual(plan.set_digest(folder), before)
        with open(os.path.join(folder, "003.obj"), "a") as f:
            f.write("\n")
        self.assertNotEqual(plan.set_digest(folder), before)
        self.assertEqual([os.path.basename(f) for f in plan.set_files(folder)][:3], ["000.obj", "001.obj", "002.obj"])
        self.assertEqual(sorted(["10.obj", "2.obj", "a1.obj"], key=plan.natural_key), ["2.obj", "10.obj", "a1.obj"])


class Summary(unittest.TestCase):
    def test_table_rows_and_errors(self):
        path = write_batch(os.path.join(WORK, "summary"), '[[pairs]]\nsource = "tube"\ntargets = "all"\n',
                           characters=("tube", "bar", "broken"))
        p = make_plan(path)
        outcomes = {
            "tube->bar": {"id": "tube->bar", "ok": True, "method": "direct", "seconds": 12.25, "earlier": True},
            "tube->bar/swim": {"id": "tube->bar/swim", "ok": True, "frames": 8},
            "tube->broken": {"id": "tube->broken", "ok": False, "error": "broken/005.obj has 746 vertices"},
            "tube->broken/swim": {"id": "tube->broken/swim", "ok": False, "skipped": True, "error": "not run"},
        }
        self.assertEqual(summary.rows(p, outcomes), [("tube->bar", "direct", "12.2 (earlier)", "1/1", "8", "-"),
                                                     ("tube->broken", "-", "-", "0/1", "0", "1")])
        text = summary.table(p, outcomes)
        self.assertIn("| pair ", text.splitlines()[0])
        self.assertEqual(text.splitlines()[-1], "error: tube->broken: broken/005.obj has 746 vertices")
        self.assertEqual(len(summary.failed(outcomes)), 2)


class Script(unittest.TestCase):
    def test_plan_only_and_exit_statuses(self):
        path = write_batch(os.path.join(WORK, "script"), '[[pairs]]\nsource = "tube"\ntarget = "bar"\n')
        code, out, err = run_batch(path, "--plan")
        self.assertEqual(code, 0, err)
        self.assertIn("to do: 1 of 1 trainings, 1 of 1 transfers", out)
        self.assertFalse(os.path.exists(os.path.join(WORK, "script", "models")))
        with open(path, "a") as f:
            f.write('[cluster]\nworkers = 0\n')
        code, out, err = run_batch(path, "--plan")
        self.assertEqual((code, err.strip()), (2, f"autodt_batch: {path}: cluster.workers: expected 1 to 4096, got 0"))

    def test_unknown_override_named_by_the_library(self):
        path = write_batch(os.path.join(WORK, "override"), '[[pairs]]\nsource = "tube"\ntarget = "bar"\n')
        with open(path) as f:
            text = f.read().replace('"gan.iterations" = 5', '"gan.iteration" = 5')
        with open(path, "w") as f:
            f.write(text)
        code, out, err = run_batch(path, "--plan")
        self.assertEqual(code, 2)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn(f"{path}: training: ", err)
        self.assertIn("gan.iteration", err)


if __name__ == "__main__":
    unittest.main()
