#!/usr/bin/env bash
# ACAP benchmark: for each real shape set, the vertex count, ms per shape for features and for
# reconstruction, the Laplacian factorisation time, the extractor's setup time (rest one-rings, and
# with --refine its own factorisation) and the round-trip errors (mean / max vertex
# error over all shapes, relative to the rest bounding-box diagonal), from `autodt roundtrip --json`.
#
#   bash scripts/bench-acap.sh [--threads N] [--variants] [SET...] [-- ROUNDTRIP-OPTIONS]
#   (default: every set in ../shared/data, 2 threads; --variants adds a row per set for each method
#   option: --normal-edge-scale 0.05, --refine, --consistency paper)
#
# Builds the CLI if needed; unpacks the sets into build/data. Timings are wall-clock throughput with N
# threads on a possibly shared machine (the load average is printed with the table), and in brackets
# the process CPU time per shape over all threads, which other load disturbs less. Extra arguments
# after --: passed to `autodt roundtrip` (e.g. -- --refine).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
data="${AUTODT_SHARED_DATA_DIR:-$root/../shared/data}"
threads=2
sets=()
extra=()
variants=0
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    --variants) variants=1; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    --) shift; extra=("$@"); break ;;
    *) sets+=("$1"); shift ;;
  esac
done
if [ ! -d "$data" ]; then echo "bench-acap: no shape sets at $data" >&2; exit 1; fi
if [ ${#sets[@]} -eq 0 ]; then
  for archive in "$data"/*.tar.xz; do sets+=("$(basename "$archive" .tar.xz)"); done
fi
[ -x "$build/bin/autodt" ] || bash "$root/scripts/build.sh" >/dev/null
bash "$data/unpack.sh" "$build/data" "${sets[@]}" >/dev/null

echo "ACAP round trip, $threads threads, $(nproc) cores${extra[*]:+, options ${extra[*]}}; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-16s %6s %8s %15s %16s %10s %9s %10s %10s\n' set shapes vertices "features ms/sh" "reconstr. ms/sh" "factor. ms" "setup ms" "mean err" "max err"
printf '%-16s %6s %8s %15s %16s\n' "" "" "" "wall (cpu)" "wall (cpu)"
row() {  # SET LABEL [OPTIONS...]
  local set=$1 label=$2
  shift 2
  local json
  json=$("$build/bin/autodt" roundtrip "$build/data/$set" --json --threads "$threads" ${extra[@]+"${extra[@]}"} "$@")
  jq -r --arg set "$label" \
    '[$set, .shapes, .vertices, .ms_features_per_shape, .cpu_ms_features_per_shape, .ms_reconstruct_per_shape,
      .cpu_ms_reconstruct_per_shape, .ms_factorization, .ms_setup, .mean_error, .max_error] | map(tostring) | join("\t")' <<<"$json" |
    while IFS=$'\t' read -r name n v f fc r rc fa su me mx; do
      printf '%-16s %6d %8d %7.2f (%5.2f) %8.2f (%5.2f) %10.1f %9.1f %10.3e %10.3e\n' "$name" "$n" "$v" "$f" "$fc" "$r" "$rc" "$fa" "$su" "$me" "$mx"
    done
}
for set in "${sets[@]}"; do
  row "$set" "$set"
  if [ "$variants" = 1 ]; then
    row "$set" "  ns=0.05" --normal-edge-scale 0.05
    row "$set" "  refine" --refine
    row "$set" "  paper cons." --consistency paper
  fi
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
