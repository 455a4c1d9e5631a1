#!/usr/bin/env bash
# Faults in training (issue 13), on the synthetic bars and the tiny preset:
#   - outputs (issue 25): transfer into a mount point (/dev/shm), --json of a name that is not UTF-8,
#     a frame collapsed to a point (warned, naming it);
#   - kill -9 during each stage (the choice by error included), then --resume;
#   - a damaged file from each stage and of the rest files (the parts' ties and rigid pieces; bytes
#     flipped), then transfer (must refuse, naming it) and --resume (must train that stage, and
#     those after it, again, or write the rest file again);
#   - a full disk during each stage (a small tmpfs, filled so that the stage's writes fail; needs root
#     to mount; skipped otherwise), then --resume with space again.
# Each case checks: the command's exit status, finished stages intact, nothing left behind
# (no *.tmp-* files), and the resumed model's transfers byte-identical to an uninterrupted run's.
#
#   bash scripts/faults.sh [WORK_DIR]      # default build/faults; prints one line per case, PASS/FAIL
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
autodt="${AUTODT_BUILD_DIR:-$root/build}/bin/autodt"
work="${1:-$root/build/faults}"
[ -x "$autodt" ] || { echo "faults: build first (bash scripts/build.sh)" >&2; exit 2; }
rm -rf "$work"
mkdir -p "$work"
train_args=(--preset tiny --seed 7 --threads 1)
fails=0
pass() { printf 'PASS  %s\n' "$1"; }
fail() { printf 'FAIL  %s: %s\n' "$1" "$2"; fails=$((fails + 1)); }

"$autodt" generate bars --output "$work/bars" --seed 3 --train 30 --test 6 >/dev/null || exit 1
src="$work/bars/source_train"
tgt="$work/bars/target_train"
train() { "$autodt" train --source "$src" --target "$tgt" "${train_args[@]}" "$@"; }
transfer_to() { "$autodt" transfer --model "$1" --input "$work/bars/source_test" --output "$2"; }
temporaries() { find "$1" -name '*.tmp-*' 2>/dev/null | wc -l; }
finished() { python3 -c 'import json,sys; print(" ".join(json.load(open(sys.argv[1]))["finished_stages"]))' "$1/manifest.json" 2>/dev/null; }
same_transfers() { diff -rq "$work/reference_out" "$1" >/dev/null; }

start=$(date +%s)
train --model "$work/reference" >/dev/null 2>"$work/reference.log" || { cat "$work/reference.log"; exit 1; }
transfer_to "$work/reference" "$work/reference_out" >/dev/null 2>&1 || exit 1
echo "reference: tiny model trained in $(( $(date +%s) - start )) s; $(ls "$work/reference" | tr '\n' ' ')"

# --- Outputs (issue 25): a folder that is a mount point, a name that is not UTF-8, a collapsed frame.
case_name="transfer into a mount point (/dev/shm)"
shm_out=/dev/shm/autodt-faults-$$
mkdir -p "$shm_out"
if ! mountpoint -q /dev/shm; then echo "SKIP  $case_name: /dev/shm is not a mount point"
elif ! "$autodt" transfer --model "$work/reference" --input "$work/bars/source_test" --output /dev/shm >"$work/shm.log" 2>&1; then
  fail "$case_name" "$(tail -1 "$work/shm.log")"
elif [ "$(find /dev/shm -maxdepth 1 -name '.shm.tmp-*' | wc -l)" -ne 0 ]; then fail "$case_name" "temporaries left in /dev/shm"
else pass "$case_name"; fi
for f in "$work"/bars/source_test/*.obj; do rm -f "/dev/shm/$(basename "$f")"; done
rm -rf "$shm_out"

case_name="transfer --json of a file name that is not UTF-8"
cp -r "$work/bars/source_test" "$work/latin1"
mv "$work/latin1/000.obj" "$work/latin1/caf$(printf '\351').obj"
if ! "$autodt" transfer --model "$work/reference" --input "$work/latin1" --output "$work/latin1_out" --json >"$work/latin1.json" 2>"$work/latin1.err"; then
  fail "$case_name" "$(tail -1 "$work/latin1.err")"
elif ! python3 -c 'import json, os, sys; j = json.load(open(sys.argv[1])); sys.exit(0 if os.fsencode(j["files"][-1]) == b"caf\xe9.obj" else 1)' "$work/latin1.json"; then
  fail "$case_name" "the JSON does not give the name back: $(cat "$work/latin1.json")"
else pass "$case_name (the name escaped as Python's surrogateescape reads it)"; fi

case_name="transfer of a frame collapsed to a point"
cp -r "$work/bars/source_test" "$work/collapsed"
awk '/^v / { print "v 0 0 0"; next } { print }' "$work/bars/source_test/001.obj" >"$work/collapsed/001.obj"
if ! "$autodt" transfer --model "$work/reference" --input "$work/collapsed" --output "$work/collapsed_out" >/dev/null 2>"$work/collapsed.err"; then
  fail "$case_name" "$(tail -1 "$work/collapsed.err")"
elif ! grep -q "warning: .*001.obj is collapsed to a point" "$work/collapsed.err"; then fail "$case_name" "no warning naming it: $(cat "$work/collapsed.err")"
else pass "$case_name (warned: $(cat "$work/collapsed.err"))"; fi

# --- kill -9 in each stage.
for stage in prepare vae_source vae_target simnet cyclegan choice; do
  case_name="kill -9 during $stage"
  model="$work/kill_$stage"
  coproc TRAIN { train --model "$model" --json 2>/dev/null; }
  pid=$TRAIN_PID
  killed=0
  while IFS= read -r line <&"${TRAIN[0]}"; do
    if [[ "$line" == *"\"stage\":\"$stage\""* ]]; then
      kill -9 "$pid" 2>/dev/null && killed=1
      break
    fi
  done
  wait "$pid" 2>/dev/null
  if [ "$killed" -ne 1 ]; then fail "$case_name" "no progress event of the stage seen"; continue; fi
  before=$(finished "$model")
  if [ -d "$model" ] && ! train --model "$model" --resume >"$work/kill_$stage.log" 2>&1; then
    fail "$case_name" "resume failed: $(tail -1 "$work/kill_$stage.log")"; continue
  fi
  if [ ! -d "$model" ]; then
    # Killed before the folder was made: a fresh run is the resume.
    train --model "$model" >"$work/kill_$stage.log" 2>&1 || { fail "$case_name" "retrain failed"; continue; }
  fi
  transfer_to "$model" "$work/kill_${stage}_out" >/dev/null 2>&1
  if [ "$(temporaries "$model")" -ne 0 ]; then fail "$case_name" "temporaries left: $(find "$model" -name '*.tmp-*')"
  elif ! same_transfers "$work/kill_${stage}_out"; then fail "$case_name" "transfers differ from the uninterrupted run's"
  else pass "$case_name (finished before: ${before:-none})"; fi
done

# --- a damaged file from each stage.
for file in source_rest.obj target_ties.npy target_rigid.npy vae_source.pt vae_target.pt simnet.pt lfd.npy G.pt F.pt; do
  case_name="damaged $file"
  model="$work/damaged_${file%%.*}"
  cp -r "$work/reference" "$model"
  size=$(stat -c %s "$model/$file")
  # 64 bytes flipped in the middle of the file.
  python3 - "$model/$file" "$size" <<'EOF'
import sys
path, size = sys.argv[1], int(sys.argv[2])
with open(path, "r+b") as f:
    f.seek(size // 2)
    chunk = f.read(64)
    f.seek(size // 2)
    f.write(bytes(b ^ 0xFF for b in chunk))
EOF
  if transfer_to "$model" "$work/damaged_out" >/dev/null 2>"$work/damaged.err"; then
    fail "$case_name" "transfer accepted the damaged file"; rm -rf "$work/damaged_out"; continue
  fi
  if ! grep -q "$file" "$work/damaged.err"; then fail "$case_name" "transfer's error does not name it: $(cat "$work/damaged.err")"; continue; fi
  if ! train --model "$model" --resume >"$work/damaged.log" 2>&1; then
    fail "$case_name" "resume failed: $(tail -1 "$work/damaged.log")"; continue
  fi
  transfer_to "$model" "$work/damaged_${file%%.*}_out" >/dev/null 2>&1
  if ! same_transfers "$work/damaged_${file%%.*}_out"; then fail "$case_name" "resumed transfers differ"
  elif [ "$(temporaries "$model")" -ne 0 ]; then fail "$case_name" "temporaries left"
  else pass "$case_name (transfer refused it; resume: $(grep -i -m1 'again' "$work/damaged.log" | sed 's/^\[[a-z_]*\] //'))"; fi
done

# --- a full disk during each stage (a tmpfs filled to leave only the space the stages before need).
if [ "$(id -u)" -ne 0 ] || ! command -v mount >/dev/null; then
  echo "SKIP  full disk: needs root to mount a tmpfs"
else
  size_of() { local s=0; for f in "$@"; do s=$((s + $(stat -c %s "$work/reference/$f"))); done; echo "$s"; }
  manifest=$(stat -c %s "$work/reference/manifest.json")
  declare -A before_stage=(
    [start]=""
    [vae_target]="source_rest.obj target_rest.obj vae_source.pt"
    [simnet]="source_rest.obj target_rest.obj vae_source.pt vae_target.pt"
    [cyclegan]="source_rest.obj target_rest.obj vae_source.pt vae_target.pt simnet.pt lfd.npy"
  )
  for stage in start vae_target simnet cyclegan; do
    case_name="full disk at $stage"
    disk="$work/disk_$stage"
    mkdir -p "$disk"
    if ! mount -t tmpfs -o size=64m tmpfs "$disk" 2>/dev/null; then echo "SKIP  $case_name: mount failed"; continue; fi
    # Room for the files before the stage, two manifests (old and new during a rewrite) and slack.
    room=$(( $(size_of ${before_stage[$stage]}) + 2 * manifest + 8192 ))
    [ "$stage" = start ] && room=0
    fallocate -l $(( 64 * 1024 * 1024 - room )) "$disk/filler" 2>/dev/null ||
      head -c $(( 64 * 1024 * 1024 - room )) /dev/zero >"$disk/filler" 2>/dev/null
    train --model "$disk/m" >"$work/disk_$stage.log" 2>&1
    status=$?
    got=$(finished "$disk/m")
    left=$(temporaries "$disk")
    rm -f "$disk/filler"
    if [ "$status" -ne 1 ]; then fail "$case_name" "exit status $status (expected 1): $(tail -1 "$work/disk_$stage.log")"
    elif [ "$(wc -l <"$work/disk_$stage.log")" -gt 1 ] && ! tail -1 "$work/disk_$stage.log" | grep -q "$disk"; then
      fail "$case_name" "the error does not name the file: $(tail -1 "$work/disk_$stage.log")"
    elif [ "$left" -ne 0 ]; then fail "$case_name" "temporaries left: $left"
    elif [ "$stage" = start ] && [ -e "$disk/m" ]; then fail "$case_name" "a model folder was left: $(ls -A "$disk/m")"
    elif [ "$stage" = start ]; then pass "$case_name (no model folder left: $(tail -1 "$work/disk_$stage.log"))"
    elif ! train --model "$disk/m" --resume >>"$work/disk_$stage.log" 2>&1; then
      fail "$case_name" "resume failed: $(tail -1 "$work/disk_$stage.log")"
    else
      transfer_to "$disk/m" "$work/disk_${stage}_out" >/dev/null 2>&1
      if same_transfers "$work/disk_${stage}_out" && [ "$(temporaries "$disk")" -eq 0 ]; then
        pass "$case_name (finished before: ${got:-none}; resumed to the same model)"
      else
        fail "$case_name" "resumed transfers differ or temporaries left"
      fi
    fi
    umount "$disk"
  done
fi

echo "faults: $fails failed"
[ "$fails" -eq 0 ]
