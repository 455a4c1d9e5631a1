"""What the batch tests share: the bars pair made small (12 training poses, 8 test poses), a set that
cannot train, training options that take seconds, and running scripts/autodt_batch.py as a user does."""

import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BUILD = os.environ.get("AUTODT_BUILD_DIR", os.path.join(ROOT, "build"))
CLI = os.path.join(BUILD, "bin", "autodt")
SCRIPT = os.path.join(ROOT, "scripts", "autodt_batch.py")
DATA = os.path.join(BUILD, "batch_tests", "data")
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(BUILD, "python"))

#: The tiny preset cut down to seconds per training (as blender_tests/test_py_training.py's QUICK).
QUICK_TRAINING = """
[training]
preset = "tiny"
seed = 1
threads = 1
set = { "vae.iterations" = 20, "simnet.iterations" = 10, "simnet.iterations2" = 5, "gan.iterations" = 5 }
"""


def bars():
    """The folder of the small bars pair (made once): source_train, target_train, source_test,
    target_truth, and broken/ (the tube's poses with one of the bar's among them: cannot train)."""
    pair = os.path.join(DATA, "bars")
    if not os.path.isdir(os.path.join(pair, "broken")):
        shutil.rmtree(pair, ignore_errors=True)
        subprocess.run([CLI, "generate", "bars", "--train", "12", "--test", "8", "--output", pair], check=True,
                       stdout=subprocess.DEVNULL)
        broken = os.path.join(pair, "broken.tmp")
        shutil.copytree(os.path.join(pair, "source_train"), broken)
        shutil.copy(os.path.join(pair, "target_train", "003.obj"), os.path.join(broken, "005.obj"))
        os.rename(broken, os.path.join(pair, "broken"))
    return pair


def write_batch(folder, pairs, characters=("tube", "bar"), extra=""):
    """A batch description in folder (made afresh) over the bars: characters tube (examples
    source_train, animation swim = source_test), bar (target_train, swim = target_truth) and broken;
    pairs as TOML [[pairs]] text. Returns its path."""
    pair = bars()
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    sets = {"tube": ("source_train", "source_test"), "bar": ("target_train", "target_truth"), "broken": ("broken", None)}
    text = [extra, QUICK_TRAINING]
    for name in characters:
        examples, animation = sets[name]
        text.append(f"[characters.{name}]\nexamples = \"{os.path.join(pair, examples)}\"")
        if animation:
            text.append(f"animations = {{ swim = \"{os.path.join(pair, animation)}\" }}")
    text.append(pairs)
    path = os.path.join(folder, "batch.toml")
    with open(path, "w") as f:
        f.write("\n".join(text) + "\n")
    return path


def run_batch(*args, timeout=600):
    """Runs scripts/autodt_batch.py ARGS; returns (exit status, stdout, stderr)."""
    out = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=timeout)
    return out.returncode, out.stdout, out.stderr


def start_batch(*args):
    return subprocess.Popen([sys.executable, SCRIPT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
