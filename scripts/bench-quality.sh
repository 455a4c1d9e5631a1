#!/usr/bin/env bash
# Transfer quality on pairs with known answers (issues 4 and 12): runs every available method on each
# pair's test shapes, scores them with `autodt evaluate` and prints one table
#   pair | method | mean error | rigid mean error | wall s
# and, for the pairs with a walk cycle, a second one: each method on the walk, its error and jitter
#   pair | method | frames | walk rigid error | jitter | source jitter | ratio | truth jitter
# and, per trained model, what training's choice measured (issue 21; no truth read: the error against
# the held-out partners and the agreement of the results' views with their sources', the partners'
# 1) beside the truth's figures of the same candidates, and which measure chose
#   pair | candidate | held-out error | agreement | truth rigid error | chosen
# (jitter: mean second difference of vertex positions over frames, over the rest's bounding-box
# diagonal; ratio = result / source: 1 is as smooth as the source), plus one contact sheet per pair.
#
#   bash scripts/bench-quality.sh [PAIR...]     (default: bars quadrupeds builds parts elephant catlion)
#
# Pairs:
#   bars, quadrupeds, builds, parts, elephant   `autodt generate PAIR` (cached: regenerated when missing, older than
#                              the autodt binary or of another seed)
#   catlion                    cat-poses <-> lion-poses from ../shared/data, corresponding by index
#                              (the lion's poses were made from the cat's), both directions; 3 folds:
#                              fold f holds out poses f, f+3, f+6 of both sets, trains on the other 6
#                              of each and transfers the held-out source poses, scored against their
#                              partners (every pose held out once: 9 scored per direction; 6 trainings,
#                              run after the baselines of both directions). Skipped with a message
#                              when ../shared/data is absent.
#   robots                     (not in the default list) Xbot <-> Ybot, the rigged robots of many parts
#                              from ../shared/data/rigged posed by one skeleton motion
#                              (scripts/make_robot_pair.py, into build/data/robots; needs Blender),
#                              both ways: rows xbot-ybot and ybot-xbot, 16 held-out poses each (from
#                              the end of the source's dance; the target set holds another dance).
#                              Skipped with a message when the data or Blender is absent.
# Methods: rest-pose, nearest-lfd, pca, direct, direct-unaligned (baselines: `autodt baseline
# --help`; direct-unaligned is direct with --align-rounds 0, the rest meshes only normalised),
# best-retrieval (per test pose the target training shape of least rigid error against the truth: it
# reads the truth, a bound on any retrieval), and
# when `autodt train` exists (and LEARNED is not 0): vcgan (trained with its default preset unless AUTODT_TRAIN_ARGS says
# otherwise, transferred through the networks: `transfer --method vcgan`), retrieval (the same
# model's retrieval by the pose correspondence), blend (the same model's blend of direct transfer and
# the networks: `transfer --method blend`), autodt (the same model as it transfers by default:
# the candidate training chose by its error on held-out pairs) and vae-floor (the
# truth itself through the trained target VAE, `autodt autoencode`: the best any mapping in latent
# space can do).
# Environment: PAIRS (the default pair list), SEED (generator seed, 1), THREADS (all cores),
# LEARNED=0 (the baselines only: minutes instead of hours), CATLION_FOLDS (which of catlion's folds 0 1 2 to run and score, default all: "0" takes a third of
# the time and scores 3 poses per direction),
# AUTODT_BENCH_DIR (default build/bench-quality), AUTODT_BUILD_DIR, AUTODT_TRAIN_ARGS (e.g.
# "--preset tiny" to try the script quickly). Errors are averaged per vertex in the truth's unit cube
# (Table 4 of the paper). Build first (scripts/build.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
autodt="$build/bin/autodt"
out="${AUTODT_BENCH_DIR:-$build/bench-quality}"
seed="${SEED:-1}"
threads="${THREADS:-$(nproc)}"
[ -x "$autodt" ] || { echo "bench-quality: $autodt not built (run scripts/build.sh)" >&2; exit 1; }
pairs=("$@")
if [ ${#pairs[@]} -eq 0 ]; then read -r -a pairs <<<"${PAIRS:-bars quadrupeds builds parts elephant catlion}"; fi
for pair in "${pairs[@]}"; do
  case "$pair" in bars|quadrupeds|builds|parts|elephant|catlion|robots) ;;
    *) echo "bench-quality: unknown pair '$pair' (bars, quadrupeds, builds, parts, elephant, catlion, robots)" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"

has_command() { "$autodt" "$1" --help >/dev/null 2>&1; }
methods="rest-pose nearest-lfd pca direct direct-unaligned best-retrieval"
learned=0
if [ "${LEARNED:-1}" != 0 ] && has_command train && has_command transfer && has_command autoencode; then methods="$methods vcgan retrieval blend autodt vae-floor"; learned=1; fi

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
table="$out/table.txt"
walk_table="$out/walk-table.txt"
printf '%-11s | %-12s | %10s | %16s | %8s\n' pair method "mean error" "rigid mean error" "wall s" >"$table"
printf '%s\n' "------------|--------------|------------|------------------|---------" >>"$table"
printf '%-11s | %-12s | %6s | %16s | %9s | %13s | %6s | %12s\n' pair method frames "walk rigid error" jitter \
  "source jitter" ratio "truth jitter" >"$walk_table"
printf '%s\n' "------------|--------------|--------|------------------|-----------|---------------|--------|-------------" >>"$walk_table"
walk_rows=0
choice_table="$out/choice-table.txt"
printf '%-11s | %-10s | %14s | %9s | %17s | %s\n' pair candidate "held-out error" agreement "truth rigid error" chosen >"$choice_table"
printf '%s\n' "------------|------------|----------------|-----------|-------------------|-------" >>"$choice_table"
declare -A truth_rigid  # "pair method" -> the table's rigid mean error

# baseline METHOD SOURCE_TRAIN TARGET_TRAIN INPUT OUTPUT LOG: one baseline's predictions for INPUT.
baseline() {
  case "$1" in
    rest-pose|nearest-lfd)
      "$autodt" baseline "$1" --target "$3" --input "$4" --output "$5" --threads "$threads" >>"$6" 2>&1 ;;
    pca|direct)
      "$autodt" baseline "$1" --source "$2" --target "$3" --input "$4" --output "$5" --threads "$threads" >>"$6" 2>&1 ;;
    direct-unaligned)
      "$autodt" baseline direct --align-rounds 0 --source "$2" --target "$3" --input "$4" --output "$5" \
        --threads "$threads" >>"$6" 2>&1 ;;
  esac
}

# best_retrieval TARGET_TRAIN INPUT OUTPUT TRUTH: per input, the target training shape nearest its truth
# (rigid error), as the prediction.
best_retrieval() {
  mkdir -p "$3"
  local scores
  scores=$(mktemp)
  local t
  for t in "$1"/*; do
    local trial
    trial=$(mktemp -d)
    local f
    for f in "$2"/*; do ln -s "$(readlink -f "$t")" "$trial/$(basename "${f%.*}").obj"; done
    "$autodt" evaluate --pred "$trial" --truth "$4" --json |
      python3 -c 'import json, sys; [print(s["name"], s["error_rigid"], sys.argv[1]) for s in json.load(sys.stdin)["per_shape"]]' "$t" >>"$scores"
    rm -rf "$trial"
  done
  sort -k1,1 -k2,2g "$scores" | awk '!seen[$1]++ { print $1, $3 }' | while read -r name best; do
    ln -s "$(readlink -f "$best")" "$3/${name%.*}.obj"
  done
  rm -f "$scores"
}

# choice_rows PAIR MODEL [LABEL]: what the model's choice measured, beside the truth's rows of PAIR for
# the same methods (LABEL, default PAIR, names the row: a fold's model).
choice_rows() {
  python3 - "${3:-$1}" "$2/manifest.json" "${truth_rigid["$1 vcgan"]:--}" "${truth_rigid["$1 direct"]:--}" \
    "${truth_rigid["$1 retrieval"]:--}" "${truth_rigid["$1 blend"]:--}" >>"$choice_table" <<'PY'
import json, sys
pair, manifest = sys.argv[1], json.load(open(sys.argv[2]))
truth = dict(zip(("vcgan", "direct", "retrieval", "blend"), sys.argv[3:]))
agreement = manifest.get("candidate_agreement", {})
judge = ("error against " + manifest["choice_refines"] if manifest.get("choice_refines")
         else "agreement" if manifest.get("choice_by_agreement") else "error")
for name, error in sorted(manifest.get("candidate_errors", {}).items(), key=lambda kv: kv[1]):
    chosen = f"<- by {judge}" if name == manifest["transfer_method"] else ""
    print(f"{pair:<11} | {name:<10} | {error:14.5f} | {agreement.get(name, float('nan')):9.2f} | {truth.get(name, '-'):>17} | {chosen}")
if not manifest.get("candidate_errors"):
    print(f"{pair:<11} | (no choice: {manifest['transfer_method']}, by the direct fit)")
PY
}

# train_model SOURCE_TRAIN TARGET_TRAIN MODEL LOG: a fresh model (the wall time is the whole training),
# its networks trained even where transfer goes direct (the vcgan and vae-floor rows need them).
train_model() {
  rm -rf "$3"
  # shellcheck disable=SC2086
  "$autodt" train --source "$1" --target "$2" --model "$3" --threads "$threads" --set direct.networks=1 \
    ${AUTODT_TRAIN_ARGS:-} >>"$4" 2>&1
}

# predict METHOD SOURCE_TRAIN TARGET_TRAIN INPUT OUTPUT MODEL TRUTH LOG: one method's predictions for
# INPUT (vcgan and autodt transfer with MODEL, trained before; vae-floor autoencodes TRUTH with it).
predict() {
  case "$1" in
    rest-pose|nearest-lfd|pca|direct|direct-unaligned) baseline "$1" "$2" "$3" "$4" "$5" "$8" ;;
    best-retrieval) best_retrieval "$3" "$4" "$5" "$7" 2>>"$8" ;;
    vcgan|retrieval|blend) "$autodt" transfer --model "$6" --method "$1" --input "$4" --output "$5" >>"$8" 2>&1 ;;
    autodt) "$autodt" transfer --model "$6" --input "$4" --output "$5" >>"$8" 2>&1 ;;
    vae-floor) "$autodt" autoencode --model "$6" --input "$7" --output "$5" >>"$8" 2>&1 ;;
  esac
}
# train_row PAIR SOURCE_TRAIN TARGET_TRAIN MODEL LOG: trains MODEL (when the learned methods are built),
# with a row of its wall time; returns 1 (and a "failed" row) when training fails.
train_row() {
  [ "$learned" = 1 ] || return 0
  local start
  start=$(now)
  : >"$5"
  train_model "$2" "$3" "$4" "$5" || { failed "$1" training "$5"; return 1; }
  printf '%-11s | %-12s | %10s | %16s | %8s\n' "$1" "(training)" - - "$(since "$start")" >>"$table"
}

# score PAIR METHOD PRED TRUTH WALL: one row of the table (the last line of evaluate's text report is
# "mean of N  error  rigid").
score() {
  local mean rigid
  read -r mean rigid < <("$autodt" evaluate --pred "$3" --truth "$4" | awk '/^mean of/ { print $4, $5 }')
  printf '%-11s | %-12s | %10.5f | %16.5f | %8s\n' "$1" "$2" "$mean" "$rigid" "$5" >>"$table"
  last_rigid=$rigid
  truth_rigid["$1 $2"]=$(printf '%.5f' "$rigid")
}
failed() {  # failed PAIR METHOD LOG
  echo "bench-quality: $1 $2 failed (see $3)" >&2
  printf '%-11s | %-12s | %10s | %16s | %8s\n' "$1" "$2" failed - - >>"$table"
}

# walk_row PAIR METHOD PRED DATA: the method's transfer of DATA/source_walk, scored and its jitter.
walk_row() {
  local rigid line
  rigid=$("$autodt" evaluate --pred "$3" --truth "$4/target_walk_truth" | awk '/^mean of/ { print $5 }')
  line=$("$autodt" evaluate --pred "$3" --truth "$4/target_walk_truth" --sequence "$4/source_walk" \
         --source-rest "$4/source_train/000.obj" --target-rest "$4/target_train/000.obj" | grep '^jitter of')
  # "jitter of N frames: prediction X  source Y  ratio Z  truth W"
  read -r frames jitter source ratio truth < <(echo "$line" | awk '{ print $3, $6, $8, $10, $12 }')
  printf '%-11s | %-12s | %6s | %16.5f | %9.6f | %13.6f | %6.2f | %12.6f\n' "$1" "$2" "$frames" "$rigid" "$jitter" \
    "$source" "$ratio" "$truth" >>"$walk_table"
  walk_rows=$((walk_rows + 1))
}

synthetic_pair() {  # synthetic_pair NAME
  local pair=$1 data="$out/$1/data"
  if [ ! -f "$data/synthetic.json" ] || [ "$autodt" -nt "$data/synthetic.json" ] ||
     ! grep -q "\"seed\":$seed," "$data/synthetic.json"; then
    echo "bench-quality: generating $pair (seed $seed)" >&2
    "$autodt" generate "$pair" --output "$data" --seed "$seed" >/dev/null
  fi
  pair_with_truth "$pair" "$data"
}

# pair_with_truth NAME DATA: every method on a pair folder laid out as `autodt generate` writes it
# (source_train, target_train, source_test, target_truth, optionally source_walk, target_walk_truth).
pair_with_truth() {
  local pair=$1 data=$2
  mkdir -p "$out/$pair"
  local walk=0
  [ -d "$data/source_walk" ] && walk=1
  local rows=("$data/source_test" "$data/target_truth")
  local labels=(--label "$pair: source test poses" --label "$pair: target truth")
  local model="$out/$pair/model" trained=1
  train_row "$pair" "$data/source_train" "$data/target_train" "$model" "$out/$pair/train.log" || trained=0
  for method in $methods; do
    local pred="$out/$pair/$method" log="$out/$pair/$method.log" start
    rm -rf "$pred" "$pred-walk"
    : >"$log"
    case "$method" in vcgan|retrieval|blend|autodt|vae-floor) [ "$trained" = 1 ] || continue ;; esac
    start=$(now)
    predict "$method" "$data/source_train" "$data/target_train" "$data/source_test" "$pred" "$model" \
      "$data/target_truth" "$log" || { failed "$pair" "$method" "$log"; continue; }
    score "$pair" "$method" "$pred" "$data/target_truth" "$(since "$start")"
    rows+=("$pred")
    labels+=(--label "$pair: $method (rigid mean error $last_rigid)")
    if [ "$walk" = 1 ]; then
      predict "$method" "$data/source_train" "$data/target_train" "$data/source_walk" "$pred-walk" "$model" \
        "$data/target_walk_truth" "$log" && walk_row "$pair" "$method" "$pred-walk" "$data" ||
        echo "bench-quality: $pair $method on the walk failed (see $log)" >&2
    fi
  done
  [ "$trained" = 1 ] && choice_rows "$pair" "$model"
  "$autodt" render "${rows[@]}" "${labels[@]}" --columns 6 --cell 160 --output "$out/$pair/sheet.png" >/dev/null
  echo "bench-quality: contact sheet $out/$pair/sheet.png" >&2
}

# catlion_folds FOLDER SOURCE_SET TARGET_SET: the folds of one direction under $out/FOLDER; the sets'
# meshes pair up by their position in natural order.
catlion_folds() {
  local dir="$out/$1"
  rm -rf "$dir"
  mkdir -p "$dir/all/source_test" "$dir/all/target_truth" "$dir/scored"
  local -a src tgt
  mapfile -t src < <(ls "$2" | grep -i '\.obj$' | sort -V)
  mapfile -t tgt < <(ls "$3" | grep -i '\.obj$' | sort -V)
  [ ${#src[@]} -eq ${#tgt[@]} ] || { echo "bench-quality: $2 and $3 hold different numbers of meshes" >&2; return 1; }
  local n=${#src[@]} i f
  # The truth of each source pose under the source pose's name: predictions are named after inputs.
  for ((i = 0; i < n; i++)); do
    ln -s "$2/${src[i]}" "$dir/all/source_test/${src[i]}"
    ln -s "$3/${tgt[i]}" "$dir/all/target_truth/${src[i]%.*}.obj"
  done
  for ((f = 0; f < catlion_folds_count; f++)); do
    local fold="$dir/fold$f"
    mkdir -p "$fold/source_train" "$fold/target_train" "$fold/source_test" "$fold/target_truth"
    for ((i = 0; i < n; i++)); do
      if [ $((i % catlion_folds_count)) -eq $f ]; then
        ln -s "$2/${src[i]}" "$fold/source_test/${src[i]}"
        ln -s "$3/${tgt[i]}" "$fold/target_truth/${src[i]%.*}.obj"
        if [[ " $catlion_selected " == *" $f "* ]]; then ln -s "$3/${tgt[i]}" "$dir/scored/${src[i]%.*}.obj"; fi
      else
        ln -s "$2/${src[i]}" "$fold/source_train/${src[i]}"
        ln -s "$3/${tgt[i]}" "$fold/target_train/${tgt[i]}"
      fi
    done
  done
}
catlion_folds_count=3
catlion_selected=${CATLION_FOLDS:-0 1 2}
for f in $catlion_selected; do
  case "$f" in 0|1|2) ;; *) echo "bench-quality: CATLION_FOLDS holds '$f' (folds are 0, 1, 2)" >&2; exit 2 ;; esac
done

# catlion_method NAME FOLDER METHOD: one method on every fold of a direction, scored on all poses
# (METHOD "training": each fold's model, with a row of the wall time).
catlion_method() {
  local name=$1 dir="$out/$2" method=$3
  local pred="$dir/$method" log="$dir/$method.log" start f
  rm -rf "$pred"
  : >"$log"
  start=$(now)
  for f in $catlion_selected; do
    local fold="$dir/fold$f"
    echo "bench-quality: $name fold $f (of 0-$((catlion_folds_count - 1))): $method" >&2
    if [ "$method" = training ]; then
      train_model "$fold/source_train" "$fold/target_train" "$fold/model" "$log"
    else
      predict "$method" "$fold/source_train" "$fold/target_train" "$fold/source_test" "$pred" "$fold/model" \
        "$fold/target_truth" "$log"
    fi || { failed "$name" "$method" "$log"; return 1; }
  done
  if [ "$method" = training ]; then
    printf '%-11s | %-12s | %10s | %16s | %8s\n' "$name" "(training)" - - "$(since "$start")" >>"$table"
  else
    score "$name" "$method" "$pred" "$dir/scored" "$(since "$start")"
  fi
}

catlion_sheet() {  # catlion_sheet NAME FOLDER: source poses, truth, then each method that finished
  local name=$1 dir="$out/$2" method
  local rows=("$dir/all/source_test" "$dir/all/target_truth")
  local label=${name/->/ to }  # the sheet's font has no '>'
  local labels=(--label "$label: source poses" --label "$label: truth (partner by index)")
  for method in $methods; do
    [ -d "$dir/$method" ] || continue
    rows+=("$dir/$method")
    labels+=(--label "$label: $method")
  done
  "$autodt" render "${rows[@]}" "${labels[@]}" --columns 9 --cell 160 --output "$dir/sheet.png" >/dev/null
  echo "bench-quality: contact sheet $dir/sheet.png" >&2
}

# Both directions of cat <-> lion: the baselines of both first (minutes), then the trainings.
catlion() {
  local data="$build/data" method
  catlion_folds cat-lion "$data/cat-poses" "$data/lion-poses"
  catlion_folds lion-cat "$data/lion-poses" "$data/cat-poses"
  for method in $methods; do
    case "$method" in vcgan|retrieval|blend|autodt|vae-floor) continue ;; esac
    catlion_method "cat->lion" cat-lion "$method" || true
    catlion_method "lion->cat" lion-cat "$method" || true
  done
  if [ "$learned" = 1 ]; then
    for direction in "cat->lion cat-lion" "lion->cat lion-cat"; do
      read -r name folder <<<"$direction"
      catlion_method "$name" "$folder" training || continue
      for method in vcgan retrieval blend autodt vae-floor; do catlion_method "$name" "$folder" "$method" || true; done
      for f in $catlion_selected; do choice_rows "$name" "$out/$folder/fold$f/model" "$name:$f"; done
    done
  fi
  catlion_sheet "cat->lion" cat-lion
  catlion_sheet "lion->cat" lion-cat
}

# The robots both ways: build/data/robots made by scripts/make_robot_pair.py (kept while up to date),
# the reverse direction the training folders with the roles swapped and its own test poses.
robots() {
  local data="$build/data/robots" reverse="$out/ybot-xbot/data"
  "${BLENDER:-blender}" --background --factory-startup --python-exit-code 1 --python "$root/scripts/make_robot_pair.py" \
    -- --data "$root/../shared/data/rigged" --output "$data" 2>&1 | grep '^make_robot_pair' >&2 || {
    echo "bench-quality: making the robots pair failed" >&2; return 1; }
  rm -rf "$reverse"
  mkdir -p "$reverse"
  ln -s "$data/target_train" "$reverse/source_train"
  ln -s "$data/source_train" "$reverse/target_train"
  ln -s "$data/target_test" "$reverse/source_test"
  ln -s "$data/source_truth" "$reverse/target_truth"
  pair_with_truth xbot-ybot "$data"
  pair_with_truth ybot-xbot "$reverse"
}

for pair in "${pairs[@]}"; do
  case "$pair" in
    robots)
      if [ ! -f "$root/../shared/data/rigged/Xbot.glb" ]; then
        echo "bench-quality: skipping robots: needs ../shared/data/rigged (Xbot.glb, Ybot.glb)" >&2
        continue
      fi
      command -v "${BLENDER:-blender}" >/dev/null || { echo "bench-quality: skipping robots: needs Blender" >&2; continue; }
      robots || true ;;
    catlion)
      if [ ! -f "$root/../shared/data/unpack.sh" ]; then
        echo "bench-quality: skipping catlion: needs ../shared/data (cat-poses, lion-poses)" >&2
        continue
      fi
      bash "$root/../shared/data/unpack.sh" "$build/data" cat-poses lion-poses >/dev/null
      catlion ;;
    *) synthetic_pair "$pair" ;;
  esac
done
cat "$table"
if [ "$walk_rows" -gt 0 ]; then echo; cat "$walk_table"; fi
if [ "$(wc -l <"$choice_table")" -gt 2 ]; then echo; cat "$choice_table"; fi
[ "$learned" = 1 ] || echo "(no learned rows: LEARNED=0, or autodt train is not built)"
echo "(seed $seed, train args '${AUTODT_TRAIN_ARGS:-}', load: $(uptime | sed 's/.*load average/load average/'))"
