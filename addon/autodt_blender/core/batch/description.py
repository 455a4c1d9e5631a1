"""The batch description: a TOML or JSON file naming the cast, the pairs, the animations and where
models and results go. Read and checked in full before anything runs; every problem is one line
naming the file and the key (BatchError).

    models = "models"                 # default "models" beside this file; every worker must see it
    results = "results"               # default "results" beside this file
    autodt = "/opt/autodt/bin/autodt" # the CLI the tasks run (default: the build's, else PATH)

    [training]                        # every pair's training
    preset = "fast"                   # fast (default), paper, tiny
    seed = 0
    threads = 1                       # threads of each task (default 1)
    set = { "gan.iterations" = 300 }  # hyperparameter overrides (autodt train --list-params)

    [cluster]                         # where tasks run (the command line overrides it)
    workers = 2                       # a local cluster of this many 1-thread workers (default: cores)
    scheduler = "tcp://host:8786"     # or a farm's scheduler

    [characters.tube]
    examples = "sets/tube"            # a folder of meshes with one connectivity
    rest = "000.obj"                  # its rest shape: file name or index (default 0)
    animations = { swim = "anims/tube_swim" }   # name -> folder of frames (or one mesh file)

    [[pairs]]
    source = "tube"
    targets = "all"                   # or target = "bar", or targets = ["bar", "box"]

In Blender (scripts/batch_transfer.py --batch) a set may also be {object = "Tube"} (its shape keys;
an animation: the object evaluated over frames = "START:END[:STEP]" or the scene's range) or
{collection = "Tubes"} (its mesh objects).
"""

import json
import os
import re
import tomllib
from dataclasses import dataclass, field

PRESETS = ("fast", "paper", "tiny")
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")
_TOP_KEYS = {"models", "results", "autodt", "training", "cluster", "characters", "pairs"}
_TRAINING_KEYS = {"preset", "seed", "threads", "set"}
_CLUSTER_KEYS = {"workers", "scheduler"}
_CHARACTER_KEYS = {"examples", "rest", "animations"}
_PAIR_KEYS = {"source", "target", "targets"}
_SCENE_KEYS = {"object", "collection", "frames"}


class BatchError(Exception):
    """A description that cannot run; str() is one line naming the file and the problem."""


@dataclass(frozen=True)
class SetRef:
    """Where a set comes from: `path` (a folder of meshes or one mesh file, absolute), or a Blender
    `object` / `collection` with optional `frames` (START, END, STEP) for an animated object."""
    key: str                     # where the description names it, for messages ("characters.tube.examples")
    path: str = ""
    object: str = ""
    collection: str = ""
    frames: tuple = ()

    @property
    def in_scene(self):
        return bool(self.object or self.collection)

    def describe(self):
        if self.object:
            return f"object '{self.object}'"
        if self.collection:
            return f"collection '{self.collection}'"
        return self.path


@dataclass(frozen=True)
class Character:
    name: str
    examples: SetRef
    rest: object = 0             # index (int) or file name (str) within the examples
    animations: dict = field(default_factory=dict)  # name -> SetRef, in the description's order


@dataclass(frozen=True)
class Training:
    preset: str = "fast"
    seed: int = 0
    threads: int = 1
    overrides: dict = field(default_factory=dict)  # hyperparameter key -> value, as given


@dataclass(frozen=True)
class Description:
    path: str                    # the file, absolute
    models: str                  # absolute folders
    results: str
    autodt: str                  # the CLI, as given ("" for the default)
    training: Training
    characters: dict             # name -> Character
    pairs: list                  # (source name, target name), in order, no repeats
    workers: int = 0             # 0: not given
    scheduler: str = ""


def load(path):
    """The Description in the TOML (.toml) or JSON (.json) file at path; BatchError when it cannot run."""
    path = os.path.abspath(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as error:
        raise BatchError(f"{path}: cannot read the batch description: {error.strerror}") from None
    try:
        if path.endswith(".json"):
            data = json.loads(raw.decode("utf-8"))
        elif path.endswith(".toml"):
            data = tomllib.loads(raw.decode("utf-8"))
        else:
            raise BatchError(f"{path}: a batch description is a .toml or .json file")
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise BatchError(f"{path}: not valid {'JSON' if path.endswith('.json') else 'TOML'}: {error}") from None
    return parse(data, path)


def parse(data, path, check_paths=True):
    """The Description of already decoded data (dicts and lists as TOML or JSON give them). Relative
    paths are taken from the file's folder; with check_paths, a set's path must exist."""
    reader = _Reader(path, check_paths)
    return reader.description(data)


class _Reader:
    def __init__(self, path, check_paths):
        self.path, self.base, self.check_paths = path, os.path.dirname(path), check_paths

    def fail(self, key, problem):
        raise BatchError(f"{self.path}: {key}: {problem}" if key else f"{self.path}: {problem}")

    def table(self, value, key, allowed):
        if not isinstance(value, dict):
            self.fail(key, f"expected a table, got {_kind(value)}")
        for name in value:
            if name not in allowed:
                self.fail(f"{key}.{name}" if key else name,
                          f"unknown key (expected {', '.join(sorted(allowed))})")
        return value

    def mapping(self, value, key):
        """A table of names the user chooses (characters, animations, overrides)."""
        return self.table(value, key, set(value) if isinstance(value, dict) else set())

    def text(self, value, key):
        if not isinstance(value, str) or not value:
            self.fail(key, f"expected a non-empty string, got {_kind(value)}")
        return value

    def whole(self, value, key, low, high):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected a whole number, got {_kind(value)}")
        if not low <= value <= high:
            self.fail(key, f"expected {low} to {high}, got {value}")
        return value

    def folder(self, value, key):
        return os.path.normpath(os.path.join(self.base, self.text(value, key)))

    def description(self, data):
        self.table(data, "", _TOP_KEYS)
        training = self.training(data.get("training", {}))
        cluster = self.table(data.get("cluster", {}), "cluster", _CLUSTER_KEYS)
        workers = self.whole(cluster["workers"], "cluster.workers", 1, 4096) if "workers" in cluster else 0
        scheduler = self.text(cluster["scheduler"], "cluster.scheduler") if "scheduler" in cluster else ""
        characters_table = self.mapping(data.get("characters", {}), "characters")
        if not characters_table:
            self.fail("characters", "no characters: add a [characters.NAME] table with its examples")
        characters = {name: self.character(name, value) for name, value in characters_table.items()}
        pairs = self.pairs(data.get("pairs"), characters)
        autodt = self.text(data["autodt"], "autodt") if "autodt" in data else ""
        if autodt and os.sep in autodt:
            autodt = os.path.normpath(os.path.join(self.base, autodt))
        return Description(self.path, self.folder(data.get("models", "models"), "models"),
                           self.folder(data.get("results", "results"), "results"), autodt, training,
                           characters, pairs, workers, scheduler)

    def training(self, value):
        t = self.table(value, "training", _TRAINING_KEYS)
        preset = self.text(t.get("preset", "fast"), "training.preset")
        if preset not in PRESETS:
            self.fail("training.preset", f"expected one of {', '.join(PRESETS)}, got '{preset}'")
        seed = self.whole(t.get("seed", 0), "training.seed", 0, 2**63 - 1)
        threads = self.whole(t.get("threads", 1), "training.threads", 1, 256)
        overrides = self.mapping(t.get("set", {}), "training.set")
        for key, v in overrides.items():
            if key in ("preset", "seed", "threads"):
                self.fail(f"training.set.{key}", f"'{key}' is a key of [training] itself, not an override")
            if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                self.fail(f"training.set.{key}", f"expected a number or \"auto\", got {_kind(v)}")
        return Training(preset, seed, threads, dict(overrides))

    def set_ref(self, value, key):
        if isinstance(value, str):
            path = self.folder(value, key)
            if self.check_paths and not os.path.exists(path):
                self.fail(key, f"no such folder or mesh file '{value}' ({path})")
            return SetRef(key, path=path)
        t = self.table(value, key, _SCENE_KEYS)
        if ("object" in t) == ("collection" in t):
            self.fail(key, "expected a path, {object = \"NAME\"} or {collection = \"NAME\"}")
        frames = ()
        if "frames" in t:
            if "object" not in t:
                self.fail(f"{key}.frames", "only an object's animation has frames")
            frames = self.frames(t["frames"], f"{key}.frames")
        if "object" in t:
            return SetRef(key, object=self.text(t["object"], f"{key}.object"), frames=frames)
        return SetRef(key, collection=self.text(t["collection"], f"{key}.collection"))

    def frames(self, value, key):
        parts = self.text(value, key).split(":")
        try:
            numbers = [int(p) for p in parts]
        except ValueError:
            numbers = []
        if len(numbers) not in (2, 3):
            self.fail(key, f"expected \"START:END[:STEP]\" (whole numbers), got '{value}'")
        start, end, step = numbers[0], numbers[1], numbers[2] if len(numbers) == 3 else 1
        if step < 1 or end < start:
            self.fail(key, f"expected END >= START and STEP >= 1, got '{value}'")
        return start, end, step

    def character(self, name, value):
        key = f"characters.{name}"
        if not _NAME.match(name):
            self.fail(key, "a character's name is letters, digits, '_', '.' and '-' (it names folders)")
        t = self.table(value, key, _CHARACTER_KEYS)
        if "examples" not in t:
            self.fail(key, "no examples: give examples = \"FOLDER\" (its example shapes)")
        examples = self.set_ref(t["examples"], f"{key}.examples")
        rest = t.get("rest", 0)
        if isinstance(rest, bool) or not isinstance(rest, (int, str)) or (isinstance(rest, int) and rest < 0):
            self.fail(f"{key}.rest", f"expected a file name or an index (0 or more), got {_kind(rest)}")
        if isinstance(rest, str) and examples.path and self.check_paths and os.path.isdir(examples.path) \
                and not os.path.isfile(os.path.join(examples.path, rest)):
            self.fail(f"{key}.rest", f"no file '{rest}' in {examples.path}")
        animations_table = self.mapping(t.get("animations", {}), f"{key}.animations")
        animations = {}
        for anim, ref in animations_table.items():
            if not _NAME.match(anim):
                self.fail(f"{key}.animations.{anim}", "an animation's name is letters, digits, '_', '.' and '-'")
            animations[anim] = self.set_ref(ref, f"{key}.animations.{anim}")
        return Character(name, examples, rest, animations)

    def pairs(self, value, characters):
        if value is None:
            self.fail("pairs", "no pairs: add [[pairs]] tables with a source and a target (or targets = \"all\")")
        if not isinstance(value, list):
            self.fail("pairs", f"expected an array of tables ([[pairs]]), got {_kind(value)}")
        out = []
        for i, entry in enumerate(value):
            key = f"pairs[{i}]"
            t = self.table(entry, key, _PAIR_KEYS)
            source = self.known(t.get("source"), f"{key}.source", characters)
            if ("target" in t) == ("targets" in t):
                self.fail(key, "give either target = \"NAME\" or targets = [\"NAME\", ...] (or \"all\")")
            if "target" in t:
                targets = [self.known(t["target"], f"{key}.target", characters)]
            elif t["targets"] == "all":
                targets = [name for name in characters if name != source]
            elif isinstance(t["targets"], list) and t["targets"]:
                targets = [self.known(n, f"{key}.targets[{j}]", characters) for j, n in enumerate(t["targets"])]
            else:
                self.fail(f"{key}.targets", f"expected \"all\" or a non-empty array of names, got {_kind(t['targets'])}")
            for target in targets:
                if target == source:
                    self.fail(key, f"'{source}' is both the source and a target: a pair is two characters")
                if (source, target) not in out:
                    out.append((source, target))
        if not out:
            self.fail("pairs", "no pairs to run")
        return out

    def known(self, value, key, characters):
        name = self.text(value, key)
        if name not in characters:
            self.fail(key, f"no character '{name}' (the characters: {', '.join(characters)})")
        return name


def _kind(value):
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, (int, float)):
        return f"a number ({value})"
    if isinstance(value, str):
        return f"'{value}'" if value else "an empty string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def to_data(d):
    """The Description as data that parse() reads back the same (absolute paths): how the Blender batch
    script hands the runner a description whose scene sets it has written out as files."""
    def set_data(ref):
        if ref.path:
            return ref.path
        data = {"object": ref.object} if ref.object else {"collection": ref.collection}
        if ref.frames:
            data["frames"] = ":".join(str(n) for n in ref.frames)
        return data

    data = {"models": d.models, "results": d.results,
            "training": {"preset": d.training.preset, "seed": d.training.seed, "threads": d.training.threads,
                         "set": dict(d.training.overrides)},
            "characters": {name: {"examples": set_data(c.examples), "rest": c.rest,
                                  "animations": {a: set_data(r) for a, r in c.animations.items()}}
                           for name, c in d.characters.items()},
            "pairs": [{"source": s, "target": t} for s, t in d.pairs]}
    if d.autodt:
        data["autodt"] = d.autodt
    cluster = {k: v for k, v in (("workers", d.workers), ("scheduler", d.scheduler)) if v}
    if cluster:
        data["cluster"] = cluster
    return data
