#!/usr/bin/env bash
# ACAP benchmark: for each real shape set, the vertex count, ms per shape for features and for
# reconstruction, the Laplacian factorisation time and the round-trip errors (mean / max vertex
# error over all shapes, relative to the rest bounding-box diagonal), from `autodt roundtrip --json`.
#
#   bash scripts/bench-acap.sh [--threads N] [SET...]     (default: every set in ../shared/data, 2 threads)
#
# Builds the CLI if needed; unpacks the sets into build/data. Timings are wall-clock throughput with N
# threads on a possibly shared machine: the load average is printed with the table.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
data="${AUTODT_SHARED_DATA_DIR:-$root/../shared/data}"
threads=2
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) sets+=("$1"); shift ;;
  esac
done
if [ ! -d "$data" ]; then echo "bench-acap: no shape sets at $data" >&2; exit 1; fi
if [ ${#sets[@]} -eq 0 ]; then
  for archive in "$data"/*.tar.xz; do sets+=("$(basename "$archive" .tar.xz)"); done
fi
[ -x "$build/bin/autodt" ] || bash "$root/scripts/build.sh" >/dev/null
bash "$data/unpack.sh" "$build/data" "${sets[@]}" >/dev/null

echo "ACAP round trip, $threads threads, $(nproc) cores; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-16s %7s %9s %14s %16s %12s %11s %11s\n' set shapes vertices "features ms/sh" "reconstr. ms/sh" "factor. ms" "mean error" "max error"
for set in "${sets[@]}"; do
  json=$("$build/bin/autodt" roundtrip "$build/data/$set" --json --threads "$threads")
  jq -r --arg set "$set" \
    '[$set, .shapes, .vertices, .ms_features_per_shape, .ms_reconstruct_per_shape, .ms_factorization, .mean_error, .max_error] |
     "\(.[0])\t\(.[1])\t\(.[2])\t\(.[3])\t\(.[4])\t\(.[5])\t\(.[6])\t\(.[7])"' <<<"$json" |
    while IFS=$'\t' read -r name n v f r fa me mx; do
      printf '%-16s %7d %9d %14.2f %16.2f %12.1f %11.3e %11.3e\n' "$name" "$n" "$v" "$f" "$r" "$fa" "$me" "$mx"
    done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
