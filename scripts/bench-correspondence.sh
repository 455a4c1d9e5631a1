#!/usr/bin/env bash
# Pose correspondence on its own (issue 12): for each pair of shape sets and each cross-character
# signal, how the true pose ranks among the other set's training shapes. Prints one table:
#   pair | signal | median rank | top-1 % | top-3 % | mean joint-angle distance of the match | note
# Rank 0: the true pose is the signal's nearest. The true pose of a source training shape is
#   - synthetic pairs (quadrupeds seeds 1 and 2, bars, builds, elephant): the target training shape whose joint
#     rotations (synthetic.json) are nearest to the source shape's, by the mean over bones of the
#     angle of R_s^T R_t in radians (each side's poses are drawn independently, so no target shape
#     has exactly the source's pose); the last column is that mean angle for the signal's match;
#   - cat-poses -> lion-poses (../shared/data, unpacked in /work/data or build/data): the lion pose of
#     the same index (the lion's poses were made from the cat's); skipped with a message if absent.
# Signals: raw light field distance, hubness-corrected (lambda 1), Gromov-Wasserstein on within-set
# ACAP distances alone (alpha 0), fused GW at each candidate alpha, and the unsupervised choice that
# `autodt match` and training use ("chosen"). Ground truth only scores here.
# Environment: PAIRS (default "quadrupeds1 quadrupeds2 bars builds elephant catlion"), THREADS (all cores),
# AUTODT_BENCH_DIR (default build/bench-correspondence), AUTODT_BUILD_DIR. Build first (scripts/build.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
autodt="$build/bin/autodt"
bench="$build/bin/bench_correspondence"
out="${AUTODT_BENCH_DIR:-$build/bench-correspondence}"
pairs="${PAIRS:-quadrupeds1 quadrupeds2 bars builds elephant catlion}"
threads="${THREADS:-$(nproc)}"
[ -x "$autodt" ] && [ -x "$bench" ] || { echo "bench-correspondence: build first (scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out"

generate() {  # generate PAIR SEED DIR (cached: regenerated when missing or older than the binary)
  if [ ! -f "$3/synthetic.json" ] || [ "$autodt" -nt "$3/synthetic.json" ]; then
    "$autodt" generate "$1" --output "$3" --seed "$2" >/dev/null
    rm -rf "$out/cache/$(basename "$3")"
  fi
}

real_set() {  # the unpacked folder of a real set, or nothing
  for d in "$root/../data/$1" /work/data/"$1" "$build/data/$1"; do
    [ -d "$d" ] && { echo "$d"; return; }
  done
}

printf '| pair | signal | median rank | top-1 %% | top-3 %% | joint angle of match | note |\n|---|---|---|---|---|---|---|\n'
for pair in $pairs; do
  case "$pair" in
    quadrupeds[0-9]*|bars|builds|elephant)
      name=${pair%%[0-9]*}; seed=${pair#"$name"}; seed=${seed:-1}
      if ! "$autodt" generate --help 2>/dev/null | grep -qw "$name"; then
        echo "bench-correspondence: skipping $pair: \`autodt generate $name\` does not exist in this build" >&2
        continue
      fi
      data="$out/$pair"
      generate "$name" "$seed" "$data"
      "$bench" "$pair" "$data/source_train" "$data/target_train" --synthetic "$data/synthetic.json" \
        --cache "$out/cache" --threads "$threads"
      ;;
    catlion)
      cat_set=$(real_set cat-poses); lion_set=$(real_set lion-poses)
      if [ -z "$cat_set" ] || [ -z "$lion_set" ]; then
        echo "bench-correspondence: skipping catlion: cat-poses / lion-poses not found (unpack ../shared/data)" >&2
        continue
      fi
      "$bench" catlion "$cat_set" "$lion_set" --by-index --cache "$out/cache" --threads "$threads"
      ;;
    *) echo "bench-correspondence: unknown pair $pair" >&2; exit 2 ;;
  esac
done
