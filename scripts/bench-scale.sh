#!/usr/bin/env bash
# Production-size characters (issue 15): training seconds, peak resident memory (/usr/bin/time -v) and
# transfer ms per frame at full resolution as the vertex count and the set size grow, with the proxy
# (proxy.vertices, see `autodt train --list-params`); for the synthetic pairs also the transfer error
# against their truth (rigid mean error, `autodt evaluate`), so a dense pair can be read beside the
# same pair at the default density.
#   bash scripts/bench-scale.sh [CASE...]
#   CASE: crane     crane -> samba, first 50 shapes each (~10k vertices)
#         face      face-poses -> face-poses (29k vertices, 9 shapes: augmented to 50)
#         quads     the quadrupeds at the default density (~4.8k / 6.4k vertices: below the proxy size)
#         quads5    the quadrupeds at density 5 (~24k / 32k)
#         quads18   the quadrupeds at density 18 (~83k / 115k)
#         quads5x200, quads5x500   density 5 with 200 / 500 training shapes per side
#         bars4     the bars at density 4 (~3k vertices; with PRESET=tiny PROXY=800 a quick check)
#   default: quads quads18 (the 100k case and its default-density reference)
# Each synthetic pair has 20 test poses (seed 1); training uses SEED (default 0). The load average
# is printed with each row: timings on a shared machine are only comparable at similar load.
# Environment: PRESET (default fast), THREADS (default all cores), SEED, PROXY (overrides
# proxy.vertices), NETWORKS (0 or 1: direct.networks; default the preset's, 1 in every preset: the
# networks trained even where direct transfer fits; 0 leaves them out there, the old fast path),
# KEEP=1 keeps the work folder.
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
work=$(mktemp -d "${TMPDIR:-/tmp}/autodt-bench-scale.XXXXXX")
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT
[ -x "$bin" ] || bash "$root/scripts/build.sh" >/dev/null
data="$build/data"
settings=()
[ -n "${PROXY:-}" ] && settings=(--set "proxy.vertices=$PROXY")
[ -n "${NETWORKS:-}" ] && settings+=(--set "direct.networks=$NETWORKS")

first_n() {  # first_n SRC DST N: links the first N meshes of SRC (natural order) into DST
  mkdir -p "$2"
  ls "$1" | sort -V | head -n "$3" | while read -r f; do ln -s "$1/$f" "$2/$f"; done
}

vertices() { grep -c '^v ' "$(ls -d "$1"/* | sort -V | head -n 1)"; }

rows=()
run_case() {  # run_case NAME SOURCE TARGET TRANSFER_INPUT [TRUTH]
  local name=$1 src=$2 tgt=$3 input=$4 truth=${5:-} model="$work/model-$1" out="$work/out-$1"
  local load_before
  load_before=$(uptime | sed 's/.*load average: //; s/,.*//')
  echo "== $name: $(ls "$src" | wc -l) x $(vertices "$src") v -> $(ls "$tgt" | wc -l) x $(vertices "$tgt") v, preset $preset, load $load_before" >&2
  /usr/bin/time -v -o "$work/time-$name" "$bin" train --source "$src" --target "$tgt" --model "$model" \
    --preset "$preset" --threads "$threads" --seed "$seed" "${settings[@]}" --json >"$work/train-$name.jsonl"
  "$bin" transfer --model "$model" --input "$input" --output "$out" --threads "$threads" --json >"$work/transfer-$name.json"
  local rigid=-
  if [ -n "$truth" ]; then
    rigid=$("$bin" evaluate --pred "$out" --truth "$truth" --json | python3 -c 'import json,sys; print("%.4f" % json.load(sys.stdin)["mean_error_rigid"])')
  fi
  rows+=("$(python3 - "$name" "$model/manifest.json" "$work/transfer-$name.json" "$work/time-$name" "$rigid" "$load_before" "$(uptime | sed 's/.*load average: //; s/,.*//')" <<'PY'
import json, re, sys
name, manifest, transfer, timing, rigid, load0, load1 = sys.argv[1:]
m = json.load(open(manifest)); t = json.load(open(transfer)); tv = open(timing).read()
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", tv).group(1)) / 1024
wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", tv).group(1).split(":")
wall_s = sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall)))
cpu_s = sum(float(re.search(rf"{k} time \(seconds\): (\S+)", tv).group(1)) for k in ("User", "System"))
s, g = m["source"], m["target"]
print(f"{name:<11} {s['vertices']:>7} {g['vertices']:>7} {s.get('proxy_vertices', s['vertices']) or s['vertices']:>6} "
      f"{g.get('proxy_vertices', g['vertices']) or g['vertices']:>6} {s['shapes']:>4} {wall_s:8.0f} {cpu_s:7.0f} {rss:8.0f} "
      f"{t['ms_per_frame']:8.1f} {rigid:>7} {load0:>5}-{load1:<5} {m['transfer_method']:<6} {'trained' if m['stages'] else 'left out'}")
PY
)")
  echo "${rows[-1]}" >&2
}

synthetic() {  # synthetic NAME DENSITY TRAIN [PAIR]
  local dir="$work/pair-$1"
  "$bin" generate "${4:-quadrupeds}" --output "$dir" --density "$2" --train "$3" --test 20 --seed 1 >/dev/null
  run_case "$1" "$dir/source_train" "$dir/target_train" "$dir/source_test" "$dir/target_truth"
  rm -rf "$dir" "$work/out-$1"
}

cases=("$@")
[ ${#cases[@]} -eq 0 ] && cases=(quads quads18)
for c in "${cases[@]}"; do
  case "$c" in
    crane)
      bash "$root/../shared/data/unpack.sh" "$data" crane samba >/dev/null
      first_n "$data/crane" "$work/crane50" 50
      first_n "$data/samba" "$work/samba50" 50
      run_case crane "$work/crane50" "$work/samba50" "$work/crane50" ;;
    face)
      bash "$root/../shared/data/unpack.sh" "$data" face-poses >/dev/null
      run_case face "$data/face-poses" "$data/face-poses" "$data/face-poses" ;;
    quads) synthetic quads 1 50 ;;
    quads5) synthetic quads5 5 50 ;;
    quads18) synthetic quads18 18 50 ;;
    quads5x200) synthetic quads5x200 5 200 ;;
    quads5x500) synthetic quads5x500 5 500 ;;
    bars4) synthetic bars4 4 50 bars ;;
    *) echo "bench-scale: unknown case $c (crane face quads quads5 quads18 quads5x200 quads5x500 bars4)" >&2; exit 2 ;;
  esac
done

echo
echo "preset $preset, threads $threads, seed $seed${PROXY:+, proxy.vertices $PROXY}; train s / cpu s: wall-clock and CPU"
echo "(user + system) seconds of the whole train command, reading the sets included; px: proxy vertices"
echo "(the mesh's own count when it is at most proxy.vertices); ms/frame: transfer at full resolution;"
echo "rigid: rigid mean error against the truth; load: 1-minute load average before and after training;"
echo "transfer: the method training chose; networks: trained, or left out where direct transfer fits"
echo "case        src v   tgt v  src px tgt px  set  train s   cpu s  peak MB  ms/frame  rigid  load        transfer networks"
printf '%s\n' "${rows[@]}"
