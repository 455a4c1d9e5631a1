"""Whether two runs of a batch gave the same models and results, byte for byte: what the tests and
scripts/bench-batch.sh check between a run on a cluster and one task at a time. A model's manifest
records how long each stage took, which no two runs share, so manifests are compared without those;
the batch's own records (timings too) are left out of the results."""

import json
import os

#: Manifest keys that measure time, not the model.
_TIMING_KEYS = ("seconds", "lfd_seconds")


def model_differences(a, b):
    """Names of the files in which model folders a and b differ (missing in one included)."""
    names = sorted(set(os.listdir(a)) | set(os.listdir(b)))
    return [n for n in names if not _same_file(os.path.join(a, n), os.path.join(b, n))]


def results_differences(a, b):
    """Relative paths of the result files (the transferred OBJs) in which result folders a and b differ."""
    files_a, files_b = _result_files(a), _result_files(b)
    return [p for p in sorted(files_a | files_b) if not _same_bytes(os.path.join(a, p), os.path.join(b, p))]


def _result_files(root):
    out = set()
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if not d.startswith(".") and not d.endswith(".partial")]
        out.update(os.path.relpath(os.path.join(folder, f), root) for f in files if not f.endswith(".json"))
    return out


def _same_file(a, b):
    if os.path.basename(a) == "manifest.json" and os.path.isfile(a) and os.path.isfile(b):
        return _without_timings(a) == _without_timings(b)
    return _same_bytes(a, b)


def _same_bytes(a, b):
    try:
        with open(a, "rb") as fa, open(b, "rb") as fb:
            return fa.read() == fb.read()
    except OSError:
        return False


def _without_timings(path):
    with open(path, encoding="utf-8") as f:
        return _strip(json.load(f))


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _TIMING_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value
