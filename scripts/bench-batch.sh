#!/usr/bin/env bash
# A batch of 6 pairs x 4 animations of generated characters (autodt generate bars, seeds 1-3: a
# tube and a bar each, 6 characters; every tube -> its bar and back; each source's 20 test poses cut
# into 4 animations of 5 frames) run one task at a time with one thread, then on a local Dask cluster
# of 2 workers x 1 thread (scripts/autodt_batch.py). Prints a table: wall seconds of each run (the
# cluster's start included), the speed-up, and whether the models and results are byte-identical
# (manifests compared without their timings). The load average is printed before and after each
# run, and first the machine's own ceiling is measured: one training (the first pair, plain CLI)
# alone, then two at once; on a shared machine two processes may get no more CPU than one, and then
# no cluster of 2 workers can be faster than one task at a time.
#   bash scripts/bench-batch.sh
# Environment: PRESET (default tiny), WORKERS (default 2), SEED (default 0).
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
preset=${PRESET:-tiny}
workers=${WORKERS:-2}
python=${AUTODT_PYTHON:-/usr/bin/python3}
work="$build/bench-batch"
[ -x "$bin" ] || bash "$root/scripts/build.sh" >/dev/null
rm -rf "$work"
mkdir -p "$work/data"

cast=""
pairs=""
for s in 1 2 3; do
  "$bin" generate bars --seed "$s" --output "$work/data/bars$s" >/dev/null
  for side in tube bar; do
    if [ $side = tube ]; then examples=source_train; poses=source_test; else examples=target_train; poses=target_truth; fi
    animations=""
    for a in 1 2 3 4; do
      folder="$work/data/bars$s/$side-walk$a"
      mkdir -p "$folder"
      ls "$work/data/bars$s/$poses" | sort -V | sed -n "$(( (a - 1) * 5 + 1 )),$(( a * 5 ))p" |
        while read -r f; do cp "$work/data/bars$s/$poses/$f" "$folder/$f"; done
      animations+="${animations:+, }walk$a = \"$folder\""
    done
    cast+="[characters.$side$s]
examples = \"$work/data/bars$s/$examples\"
animations = { $animations }
"
  done
  pairs+="[[pairs]]
source = \"tube$s\"
target = \"bar$s\"
[[pairs]]
source = \"bar$s\"
target = \"tube$s\"
"
done

describe() {  # describe NAME: a description whose models and results go under $work/NAME
  cat >"$work/$1.toml" <<EOF
models = "$1/models"
results = "$1/results"
[training]
preset = "$preset"
seed = $seed
threads = 1
$cast
$pairs
EOF
  echo "$work/$1.toml"
}

load() { uptime | sed 's/.*load average: //; s/,.*//'; }

run() {  # run NAME ARGS...: prints "wall_s load_before load_after"
  local name=$1; shift
  local before start end
  before=$(load)
  start=$(date +%s.%N)
  if ! "$python" "$root/scripts/autodt_batch.py" "$(describe "$name")" "$@" >"$work/$name.log" 2>&1; then
    echo "bench-batch: the $name run failed; its log: $work/$name.log" >&2
    tail -n 20 "$work/$name.log" >&2
    exit 1
  fi
  end=$(date +%s.%N)
  echo "$("$python" -c "print(f'{$end - $start:.1f}')") $before $(load)"
}

echo "bench-batch: 6 pairs x 4 animations (bars, seeds 1-3), preset $preset, seed $seed, $(nproc) cores"
train_once() {  # train_once MODEL: the first pair's training, one thread
  "$bin" train --source "$work/data/bars1/source_train" --target "$work/data/bars1/target_train" --model "$1" \
    --preset "$preset" --seed "$seed" --threads 1 >"$1.log" 2>&1 || { echo "bench-batch: training failed: $1.log" >&2; exit 1; }
}
mkdir -p "$work/ceiling"
ceiling_l0=$(load)
start=$(date +%s.%N); train_once "$work/ceiling/alone"; alone_s=$("$python" -c "print(f'{$(date +%s.%N) - $start:.1f}')")
start=$(date +%s.%N); train_once "$work/ceiling/a" & train_once "$work/ceiling/b"; wait
both_s=$("$python" -c "print(f'{$(date +%s.%N) - $start:.1f}')")
ceiling_l1=$(load)
read -r seq_s seq_l0 seq_l1 < <(run sequential --sequential)
read -r par_s par_l0 par_l1 < <(run cluster --workers "$workers")

same=$(PYTHONPATH="$root/addon" "$python" - "$work" <<'PY'
import os, sys
from autodt_blender.core.batch import identity
work = sys.argv[1]
models = sorted(n for n in os.listdir(f"{work}/sequential/models") if not n.endswith(".lock"))
same_models = sum(1 for n in models if not identity.model_differences(f"{work}/sequential/models/{n}", f"{work}/cluster/models/{n}"))
differ = identity.results_differences(f"{work}/sequential/results", f"{work}/cluster/results")
objs = sum(1 for d, _, files in os.walk(f"{work}/sequential/results") for f in files if f.endswith(".obj"))
print(f"{same_models}/{len(models)} models identical, {objs - len(differ)}/{objs} result OBJs identical")
PY
)
echo
echo "| run | workers x threads | wall s | load before -> after |"
echo "|---|---|---|---|"
printf '| one task at a time | 1 x 1 | %s | %s -> %s |\n' "$seq_s" "$seq_l0" "$seq_l1"
printf '| local cluster | %s x 1 | %s | %s -> %s |\n' "$workers" "$par_s" "$par_l0" "$par_l1"
echo
echo "this machine's ceiling for 2 at once (load $ceiling_l0 -> $ceiling_l1): one training alone $alone_s s, two at once" \
  "$both_s s: $("$python" -c "print(f'{2 * $alone_s / $both_s:.2f}')")x"
echo "speed-up $("$python" -c "print(f'{$seq_s / $par_s:.2f}')")x; $same"
grep -E '^\|' "$work/cluster.log" | head -n 9
echo "logs: $work/sequential.log $work/cluster.log"
