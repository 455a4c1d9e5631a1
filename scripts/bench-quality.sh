#!/usr/bin/env bash
# Transfer quality on the synthetic pairs with known answers (issue 4): generates each pair (cached:
# regenerated only when missing or older than the autodt binary), runs every available method on its
# test shapes, scores them with `autodt evaluate` and prints one table:
#   pair | method | mean error | rigid mean error | wall s
# plus one contact sheet per pair (source, truth, each method; rows of the first test shapes).
#
# Methods: rest-pose, nearest-lfd, pca (baselines), and vcgan when `autodt train` and
# `autodt transfer` exist (trained with their default preset unless AUTODT_TRAIN_ARGS says otherwise).
# Environment: PAIRS (default "bars quadrupeds"), SEED (1), THREADS (all cores),
# AUTODT_BENCH_DIR (default build/bench-quality), AUTODT_BUILD_DIR, AUTODT_TRAIN_ARGS.
# Build first (scripts/build.sh). Errors are averaged per vertex in the truth's unit cube (Table 4).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
autodt="$build/bin/autodt"
out="${AUTODT_BENCH_DIR:-$build/bench-quality}"
pairs="${PAIRS:-bars quadrupeds}"
seed="${SEED:-1}"
threads="${THREADS:-$(nproc)}"
[ -x "$autodt" ] || { echo "bench-quality: $autodt not built (run scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out"

has_command() { "$autodt" "$1" --help >/dev/null 2>&1; }
methods="rest-pose nearest-lfd pca"
if has_command train && has_command transfer; then methods="$methods vcgan"; fi

now() { date +%s.%N; }
table="$out/table.txt"
printf '%-11s | %-12s | %10s | %16s | %8s\n' pair method "mean error" "rigid mean error" "wall s" >"$table"
printf '%s\n' "------------|--------------|------------|------------------|---------" >>"$table"

for pair in $pairs; do
  data="$out/$pair/data"
  if [ ! -f "$data/synthetic.json" ] || [ "$autodt" -nt "$data/synthetic.json" ] ||
     ! grep -q "\"seed\":$seed," "$data/synthetic.json"; then
    echo "bench-quality: generating $pair (seed $seed)" >&2
    "$autodt" generate "$pair" --output "$data" --seed "$seed" >/dev/null
  fi
  sets=(--target "$data/target_train" --input "$data/source_test")
  rows=("$data/source_test" "$data/target_truth")
  labels=(--label "$pair: source test poses" --label "$pair: target truth")
  for method in $methods; do
    pred="$out/$pair/$method"
    rm -rf "$pred"
    log="$out/$pair/$method.log"
    start=$(now)
    case "$method" in
      rest-pose|nearest-lfd)
        "$autodt" baseline "$method" "${sets[@]}" --output "$pred" --threads "$threads" >"$log" 2>&1 ;;
      pca)
        "$autodt" baseline pca --source "$data/source_train" "${sets[@]}" --output "$pred" --threads "$threads" >"$log" 2>&1 ;;
      vcgan)
        rm -rf "$out/$pair/model"  # a fresh model each run: the wall time is the whole training
        # shellcheck disable=SC2086
        "$autodt" train --source "$data/source_train" --target "$data/target_train" --model "$out/$pair/model" \
          --threads "$threads" ${AUTODT_TRAIN_ARGS:-} >"$log" 2>&1 &&
        "$autodt" transfer --model "$out/$pair/model" --input "$data/source_test" --output "$pred" >>"$log" 2>&1 ;;
    esac || { echo "bench-quality: $pair $method failed (see $log)" >&2; printf '%-11s | %-12s | %10s | %16s | %8s\n' \
              "$pair" "$method" failed - - >>"$table"; continue; }
    wall=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }')
    # The last line of the text report: "mean of N  error  rigid".
    read -r mean rigid < <("$autodt" evaluate --pred "$pred" --truth "$data/target_truth" | awk '/^mean of/ { print $4, $5 }')
    printf '%-11s | %-12s | %10.5f | %16.5f | %8s\n' "$pair" "$method" "$mean" "$rigid" "$wall" >>"$table"
    rows+=("$pred")
    labels+=(--label "$pair: $method (rigid mean error $rigid)")
  done
  "$autodt" render "${rows[@]}" "${labels[@]}" --columns 6 --cell 160 --output "$out/$pair/sheet.png" >/dev/null
  echo "bench-quality: contact sheet $out/$pair/sheet.png" >&2
done
cat "$table"
echo "(load: $(uptime | sed 's/.*load average/load average/'))"
