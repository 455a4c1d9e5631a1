#!/usr/bin/env bash
# ACAP benchmark: for each real shape set, the vertex count, ms per shape for features and for
# reconstruction, the Laplacian factorisation time and the round-trip errors (mean / max vertex
# error over all shapes, relative to the rest bounding-box diagonal), from `autodt roundtrip --json`.
#
#   bash scripts/bench-acap.sh [--threads N] [SET...] [-- ROUNDTRIP-OPTIONS]
#   (default: every set in ../shared/data, 2 threads)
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
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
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
printf '%-16s %6s %8s %15s %16s %10s %10s %10s\n' set shapes vertices "features ms/sh" "reconstr. ms/sh" "factor. ms" "mean err" "max err"
printf '%-16s %6s %8s %15s %16s\n' "" "" "" "wall (cpu)" "wall (cpu)"
for set in "${sets[@]}"; do
  json=$("$build/bin/autodt" roundtrip "$build/data/$set" --json --threads "$threads" ${extra[@]+"${extra[@]}"})
  jq -r --arg set "$set" \
    '[$set, .shapes, .vertices, .ms_features_per_shape, .cpu_ms_features_per_shape, .ms_reconstruct_per_shape,
      .cpu_ms_reconstruct_per_shape, .ms_factorization, .mean_error, .max_error] | map(tostring) | join("\t")' <<<"$json" |
    while IFS=$'\t' read -r name n v f fc r rc fa me mx; do
      printf '%-16s %6d %8d %7.2f (%5.2f) %8.2f (%5.2f) %10.1f %10.3e %10.3e\n' "$name" "$n" "$v" "$f" "$fc" "$r" "$rc" "$fa" "$me" "$mx"
    done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
