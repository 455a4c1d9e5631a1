#!/usr/bin/env bash
# VC-GAN training and transfer cost on this machine: a table per stage (seconds, iterations), peak
# resident memory of the whole run, and transfer ms per frame (reconstruction included).
#   bash scripts/bench-train.sh [PAIR...]     PAIR: horse (horse-gallop -> horse-collapse, 48 / 53
#                                             shapes, 8,431 vertices), crane (crane -> samba, first 50
#                                             shapes each, ~10k vertices), bars (synthetic, ~800
#                                             vertices, also run with --preset paper), parts (autodt
#                                             generate parts --density 2.2: 50 + 50 shapes of 12.9k /
#                                             17.6k vertices, 8 parts each); default horse crane
# The CPU may be shared: the load average is printed before and after each pair (rerun when it was
# high). On a loaded machine OpenMP's spinning worker threads take the cores from the ones doing the
# work (a CycleGAN iteration at 8k vertices, load 6 on 2 cores: 5.2 s with 2 threads, 2.1 s with
# OMP_WAIT_POLICY=passive, 1.3 s with 1 thread), so autodt sets passive unless OMP_WAIT_POLICY is
# set; the policy in effect is printed with the load.
# Environment: PRESET (default fast), THREADS (default all cores), SEED (default 0).
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
work=$(mktemp -d /tmp/autodt-bench-train.XXXXXX)
trap 'rm -rf "$work"' EXIT
[ -x "$bin" ] || bash "$root/scripts/build.sh" >/dev/null
data="$build/data"

first_n() {  # first_n SRC DST N: links the first N meshes of SRC (natural order) into DST
  mkdir -p "$2"
  ls "$1" | sort -V | head -n "$3" | while read -r f; do ln -s "$1/$f" "$2/$f"; done
}

run_pair() {  # run_pair NAME SOURCE TARGET TRANSFER_INPUT PRESET
  local name=$1 src=$2 tgt=$3 input=$4 p=$5 model="$work/model-$1-$5"
  echo
  echo "== $name: $(ls "$src" | wc -l) -> $(ls "$tgt" | wc -l) shapes, preset $p, threads $threads, OMP_WAIT_POLICY ${OMP_WAIT_POLICY:-passive}, load: $(uptime | sed 's/.*load average: //')"
  /usr/bin/time -f '%M %e' -o "$work/time" "$bin" train --source "$src" --target "$tgt" --model "$model" \
    --preset "$p" --threads "$threads" --seed "$seed" --json >"$work/train.jsonl"
  read -r rss wall <"$work/time"
  echo "load after training: $(uptime | sed 's/.*load average: //')"
  "$bin" transfer --model "$model" --input "$input" --output "$work/out-$name" --threads "$threads" --json >"$work/transfer.json"
  python3 - "$model/manifest.json" "$work/transfer.json" "$rss" "$wall" <<'PY'
import json, sys
m = json.load(open(sys.argv[1])); t = json.load(open(sys.argv[2]))
rss_mb = int(sys.argv[3]) / 1024; wall = float(sys.argv[4])
print(f"{'stage':<12} {'seconds':>9} {'iterations':>11}  final values")
total = 0
for s in m["finished_stages"]:
    r = m["stages"][s]; total += r["seconds"]; v = r["values"]
    it = v.get("iterations", m["hyper"].get("gan.iterations") if s == "cyclegan" else 0)
    extra = " ".join(f"{k}={x:.4g}" for k, x in sorted(v.items()) if k not in ("iterations",))
    print(f"{s:<12} {r['seconds']:9.1f} {int(it):11d}  {extra}")
if "cyclegan" not in m["finished_stages"]:
    print("(no network stages: direct transfer fits and direct.networks is 0)")
print(f"{'all stages':<12} {total:9.1f}")
print(f"whole command {wall:.1f} s (with feature extraction), peak RSS {rss_mb:.0f} MB")
print(f"transfer: {t['frames']} frames, {t['ms_per_frame']:.1f} ms per frame (ACAP features, networks, reconstruction)")
PY
}

pairs=("$@")
[ ${#pairs[@]} -eq 0 ] && pairs=(horse crane)
for pair in "${pairs[@]}"; do
  case "$pair" in
    horse)
      bash "$root/../shared/data/unpack.sh" "$data" horse-gallop horse-collapse >/dev/null
      run_pair horse "$data/horse-gallop" "$data/horse-collapse" "$data/horse-gallop" "$preset" ;;
    crane)
      bash "$root/../shared/data/unpack.sh" "$data" crane samba >/dev/null
      first_n "$data/crane" "$work/crane50" 50
      first_n "$data/samba" "$work/samba50" 50
      run_pair crane "$work/crane50" "$work/samba50" "$work/crane50" "$preset" ;;
    bars)
      "$bin" generate bars --output "$work/bars" --train 50 --test 20 --seed 1 >/dev/null
      run_pair bars "$work/bars/source_train" "$work/bars/target_train" "$work/bars/source_test" "$preset"
      if [ "$preset" != paper ] && [ -z "${SKIP_PAPER:-}" ]; then
        run_pair bars "$work/bars/source_train" "$work/bars/target_train" "$work/bars/source_test" paper
      fi ;;
    parts)
      "$bin" generate parts --output "$work/parts" --train 50 --test 20 --walk 0 --density 2.2 --seed 1 >/dev/null
      run_pair parts "$work/parts/source_train" "$work/parts/target_train" "$work/parts/source_test" "$preset" ;;
    *) echo "bench-train: unknown pair $pair (horse, crane, bars, parts)" >&2; exit 2 ;;
  esac
done
