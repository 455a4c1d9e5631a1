#!/usr/bin/env bash
# Light field distance benchmark: ms per descriptor (rendering + features, one thread) for the horse
# (16.8k faces) and the face (58k faces) with the default renderer (silhouettes by the CPU
# rasteriser) and, for comparison, with OSMesa's silhouettes; microseconds per pair comparison; and
# the wall time of a 48 x 48 distance matrix (horse-gallop x horse-collapse[0:48]) including all 96
# descriptors.
#
#   bash scripts/bench-lfd.sh [--threads N]       (default: 2 threads for the matrix)
#
# Targets on the 2-core machine: <= 100 ms per descriptor at 17k faces, <= 20 us per comparison,
# the 48 x 48 matrix <= 10 s. Builds bench_lfd if needed and unpacks the sets into build/data.
# Wall times on a shared machine grow with its load (printed with the table); the "cpu" columns
# are the calling thread's CPU time, steadier when other jobs compete for the cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
data="${AUTODT_SHARED_DATA_DIR:-$root/../shared/data}"
threads=2
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads="$2"; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "bench-lfd: unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ ! -d "$data" ]; then echo "bench-lfd: no shape sets at $data" >&2; exit 1; fi
if [ ! -x "$build/bin/bench_lfd" ]; then
  bash "$root/scripts/build.sh" >/dev/null
  cmake --build "$build" --target bench_lfd >/dev/null
fi
bash "$data/unpack.sh" "$build/data" horse-gallop horse-collapse face-poses >/dev/null
bench="$build/bin/bench_lfd"
value() { sed -n "s/^$1 //p"; }

echo "LFD benchmark, $(nproc) cores; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-34s %10s %10s %s\n' measurement wall cpu target
for mesh in horse-gallop/0001.obj face-poses/$(ls "$build/data/face-poses" | head -1); do
  for backend in software osmesa; do
    out=$("$bench" descriptor "$build/data/$mesh" 5 "$backend")
    faces=$(value faces <<<"$out")
    if [ "$backend" = software ]; then
      label="ms/descriptor ($faces faces)"
      target=$([ "$faces" -lt 20000 ] && echo '<= 100' || echo '')
    else
      label="  same, OSMesa silhouettes"
      target=""
    fi
    printf '%-34s %10s %10s %s\n' "$label" "$(value descriptor_ms <<<"$out")" \
      "$(awk '{s+=$2} END {printf "%.1f", s}' < <(grep -E '^(render|features)_cpu_ms' <<<"$out"))" "$target"
    printf '%-34s %10s %10s\n' "    of which rendering ms" "$(value render_ms <<<"$out")" "$(value render_cpu_ms <<<"$out")"
  done
done
out=$("$bench" compare "$build/data/horse-gallop" 20000)
printf '%-34s %10s %10s %s\n' "us/comparison (lfd_distance)" "$(value compare_us <<<"$out")" "$(value compare_cpu_us <<<"$out")" "<= 20"
printf '%-34s %10s %10s\n' "us/comparison (in a matrix)" "$(value matrix_compare_us <<<"$out")" "$(value matrix_compare_cpu_us <<<"$out")"
out=$("$bench" matrix "$build/data/horse-gallop" "$build/data/horse-collapse" 48 "$threads")
printf '%-34s %10s %10s %s\n' "48x48 matrix s ($threads threads)" "$(value total_s <<<"$out")" "" "<= 10"
printf '%-34s %10s\n' "  of which descriptors s" "$(value descriptors_s <<<"$out")"
printf '%-34s %10s\n' "  mean distance" "$(value mean_lfd <<<"$out")"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
