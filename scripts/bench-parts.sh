#!/usr/bin/env bash
# Characters of several parts (issue 22): direct transfer through a trained model, scored against the
# truth, as each set's ties between parts are chosen and its parts grouped. One row per pair,
# parts.tie_stretch and parts.group_bend value:
#   pair | tie_stretch | group_bend | ties kept (source, target) | rigid mean error | worst part / whole |
#   parts above 2x | worst drift | parts drifting above 2x
# (drift: a part's error over its neighbours', the nearest vertices of other parts: autodt evaluate)
# (parts.tie_stretch: a tie whose length changes in the examples by more than this share of the rest's
# bounding-box diagonal is left out; 0 keeps every tie of the rest, as before; parts.group_bend: tied
# parts that move as one rigid body in the examples are one group, which the surface map pairs with
# a group of the other character; 0: each part alone). Direct transfer owes
# nothing to the networks, so the network stages are cut to one iteration each: a row costs the
# minutes of preparing the sets (ACAP features, proxies, the surface map, the pose correspondence).
#   bash scripts/bench-parts.sh [PAIR...]   PAIR: xbot-ybot, ybot-xbot (the rigged robots, made by
#                                           scripts/make_robot_pair.py into build/data/robots; needs
#                                           ../shared/data/rigged and Blender), parts (autodt generate
#                                           parts, seed 1); default all three
# Environment: STRETCH (the values, default "0 0.02 0.01 0.005"), GROUP_BEND (the values, default
# "0.005"), THREADS (all cores), SEED (1),
# AUTODT_BUILD_DIR, KEEP=1 keeps the work folder.
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
seed=${SEED:-1}
read -r -a stretches <<<"${STRETCH:-0 0.02 0.01 0.005}"
read -r -a group_bends <<<"${GROUP_BEND:-0.005}"
work=$(mktemp -d "${TMPDIR:-/tmp}/autodt-bench-parts.XXXXXX")
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT
[ -x "$bin" ] || bash "$root/scripts/build.sh" >/dev/null
cut=(--set vae.iterations=1 --set gan.iterations=1 --set simnet.iterations=1 --set simnet.iterations2=0)

robots() {  # makes build/data/robots (kept while up to date)
  [ -f "$root/../shared/data/rigged/Xbot.glb" ] || { echo "bench-parts: skipping the robots: needs ../shared/data/rigged" >&2; return 1; }
  command -v "${BLENDER:-blender}" >/dev/null || { echo "bench-parts: skipping the robots: needs Blender" >&2; return 1; }
  "${BLENDER:-blender}" --background --factory-startup --python-exit-code 1 --python "$root/scripts/make_robot_pair.py" \
    -- --data "$root/../shared/data/rigged" --output "$build/data/robots" 2>&1 | grep '^make_robot_pair' >&2
}

row() {  # row PAIR SOURCE TARGET INPUT TRUTH
  local pair=$1 src=$2 tgt=$3 input=$4 truth=$5 s g model out
  for s in "${stretches[@]}"; do for g in "${group_bends[@]}"; do
    model="$work/$pair-$s-$g" out="$work/$pair-$s-$g.out"
    "$bin" train --source "$src" --target "$tgt" --model "$model" --preset "$preset" --threads "$threads" --seed "$seed" \
      "${cut[@]}" --set "parts.tie_stretch=$s" --set "parts.group_bend=$g" --json >"$model.jsonl"
    "$bin" transfer --model "$model" --input "$input" --output "$out" --method direct --threads "$threads" >/dev/null
    "$bin" evaluate --pred "$out" --truth "$truth" --json >"$out.json"
    python3 - "$pair" "$s" "$g" "$model/manifest.json" "$out.json" <<'PY'
import json, sys
pair, s, g, manifest, scores = sys.argv[1:]
m = json.load(open(manifest)); e = json.load(open(scores))
whole = e["mean_error_rigid"]; parts = e.get("part_mean_error_rigid") or [whole]
worst = max(parts) / whole
above = sum(p > 2 * whole for p in parts)
near = e.get("part_neighbour_error_rigid") or [whole]
drift = [p / n if n > 0 else 1.0 for p, n in zip(parts, near)]
print(f"| {pair} | {s} | {g} | {m['source']['ties']}, {m['target']['ties']} | {whole:.5f} | {worst:.2f}x | {above} of {len(parts)} "
      f"| {max(drift):.2f} | {sum(d > 2 for d in drift)} |", flush=True)
PY
    rm -rf "$model" "$out"
  done; done
}

pairs=("$@")
[ ${#pairs[@]} -eq 0 ] && pairs=(xbot-ybot ybot-xbot parts)
echo "load: $(uptime | sed 's/.*load average: //'), preset $preset (network stages cut), threads $threads, seed $seed"
echo "| pair | tie_stretch | group_bend | ties (source, target) | rigid mean error | worst part / whole | parts above 2x | worst drift | drifting above 2x |"
echo "|---|---|---|---|---|---|---|---|---|"
made_robots=
for pair in "${pairs[@]}"; do
  case "$pair" in
    xbot-ybot | ybot-xbot)
      if [ -z "$made_robots" ]; then robots && made_robots=1 || made_robots=0; fi
      [ "$made_robots" = 1 ] || continue
      r="$build/data/robots"
      if [ "$pair" = xbot-ybot ]; then row "$pair" "$r/source_train" "$r/target_train" "$r/source_test" "$r/target_truth"
      else row "$pair" "$r/target_train" "$r/source_train" "$r/target_test" "$r/source_truth"; fi ;;
    parts)
      "$bin" generate parts --output "$work/parts" --seed 1 >/dev/null
      row parts "$work/parts/source_train" "$work/parts/target_train" "$work/parts/source_test" "$work/parts/target_truth" ;;
    *) echo "bench-parts: unknown pair '$pair' (xbot-ybot, ybot-xbot, parts)" >&2; exit 2 ;;
  esac
done
echo "load after: $(uptime | sed 's/.*load average: //')"
