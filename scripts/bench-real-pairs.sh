#!/usr/bin/env bash
# VC-GAN between real unpaired sets that have no ground truth (issue 5), for a person to judge:
#   lion: lion-poses -> cat-poses (9 poses each, augmented to 50 by training; every pose transferred)
#   crane: crane -> samba (every third of the first 150 frames each for training; crane frames
#          150-174, unseen in training, transferred as an animation)
# For each pair: trains with the default preset (or PRESET), transfers, prints one table
#   pair | frames | LFD(result, source) | LFD(target rest, source) | train s | transfer ms/frame
# where the second LFD column is what doing nothing scores (smaller: more alike), and writes a contact
# sheet (source frames above their transfers) under build/bench-real-pairs/PAIR/sheet.png.
#   bash scripts/bench-real-pairs.sh [lion] [crane]     (default: both)
# Environment: PRESET (default fast), THREADS (all cores), SEED (0), AUTODT_BUILD_DIR.
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
out="$build/bench-real-pairs"
data="$build/data"
[ -x "$bin" ] || bash "$root/scripts/build.sh" >/dev/null
[ -d "$root/../shared/data" ] || { echo "bench-real-pairs: needs ../shared/data (the real shape sets)" >&2; exit 1; }
mkdir -p "$out"

pick() {  # pick SRC DST FIRST LAST STEP: links frames FIRST..LAST (0-based, natural order) every STEP
  rm -rf "$2"; mkdir -p "$2"
  ls "$1" | sort -V | awk -v a="$3" -v b="$4" -v s="$5" 'NR - 1 >= a && NR - 1 <= b && (NR - 1 - a) % s == 0' |
    while read -r f; do ln -s "$1/$f" "$2/$f"; done
}

mean_lfd() {  # mean_lfd DIR_A DIR_B_OR_FILE: mean LFD of same-named files (or of each A file to one file)
  local sum=0 n=0 d
  for a in $(ls "$1" | sort -V); do
    if [ -d "$2" ]; then b="$2/${a%.*}.obj"; else b="$2"; fi
    d=$("$bin" lfd "$1/$a" "$b")
    sum=$((sum + d)); n=$((n + 1))
  done
  awk -v s="$sum" -v n="$n" 'BEGIN { printf "%.0f", s / n }'
}

table="$out/table.txt"
printf '%-6s | %6s | %20s | %24s | %8s | %18s\n' pair frames "LFD(result, source)" "LFD(target rest, source)" \
  "train s" "transfer ms/frame" >"$table"
run_pair() {  # run_pair NAME SOURCE_TRAIN TARGET_TRAIN INPUT
  local name=$1 model="$out/$1/model" result="$out/$1/result"
  rm -rf "$model" "$result"
  echo "bench-real-pairs: training $name ($(ls "$2" | wc -l) -> $(ls "$3" | wc -l) shapes, preset $preset)" >&2
  local start end
  start=$(date +%s.%N)
  "$bin" train --source "$2" --target "$3" --model "$model" --preset "$preset" --threads "$threads" --seed "$seed" \
    --json >"$out/$name/train.jsonl"
  end=$(date +%s.%N)
  "$bin" transfer --model "$model" --input "$4" --output "$result" --threads "$threads" --json >"$out/$name/transfer.json"
  local ms
  ms=$(python3 -c "import json,sys; print('%.1f' % json.load(open(sys.argv[1]))['ms_per_frame'])" "$out/$name/transfer.json")
  local rest
  rest="$3/$(ls "$3" | sort -V | head -n 1)"
  printf '%-6s | %6s | %20s | %24s | %8.0f | %18s\n' "$name" "$(ls "$4" | wc -l)" "$(mean_lfd "$4" "$result")" \
    "$(mean_lfd "$4" "$rest")" "$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" "$ms" >>"$table"
  "$bin" render "$4" "$result" --label "$name: source" --label "$name: VC-GAN transfer" --columns 9 --cell 160 \
    --output "$out/$name/sheet.png" >/dev/null
  echo "bench-real-pairs: contact sheet $out/$name/sheet.png" >&2
}

pairs=("$@")
[ ${#pairs[@]} -eq 0 ] && pairs=(lion crane)
for pair in "${pairs[@]}"; do
  mkdir -p "$out/$pair"
  case "$pair" in
    lion)
      bash "$root/../shared/data/unpack.sh" "$data" lion-poses cat-poses >/dev/null
      run_pair lion "$data/lion-poses" "$data/cat-poses" "$data/lion-poses" ;;
    crane)
      bash "$root/../shared/data/unpack.sh" "$data" crane samba >/dev/null
      pick "$data/crane" "$out/crane/source_train" 0 149 3
      pick "$data/samba" "$out/crane/target_train" 0 149 3
      pick "$data/crane" "$out/crane/input" 150 174 1
      run_pair crane "$out/crane/source_train" "$out/crane/target_train" "$out/crane/input" ;;
    *) echo "bench-real-pairs: unknown pair '$pair' (lion, crane)" >&2; exit 2 ;;
  esac
done
cat "$table"
echo "(preset $preset, threads $threads, load: $(uptime | sed 's/.*load average: //'))"
