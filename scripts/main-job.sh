#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, makes the sample scene, runs the headless
# Blender batch transfer on it (training once: the model is cached on its inputs in
# build/model-cache) and writes the result .blend and a contact sheet of source and transferred
# frames. Prints both paths. Idempotent; with nothing changed it takes seconds.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
blender="${BLENDER:-blender}"
out="$build/main-job"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}

bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh"
bash "$root/scripts/package-addon.sh" >/dev/null
set +e
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$root/scripts/make_sample_scenes.py" 2>&1 | grep -E '^make_sample_scenes|Error'
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then echo "main-job: making the sample scene FAILED (exit $status)" >&2; exit "$status"; fi
scene="$root/sample_scenes/tube_to_bar.blend"

mkdir -p "$out"
rm -rf "$out/frames"
start=$(date +%s)
set +e
"$blender" --background "$scene" --factory-startup --python "$root/scripts/batch_transfer.py" -- \
  --source Tube --target Bar --animation Tube --preset "${AUTODT_PRESET:-fast}" --seed 1 \
  --cache "$build/model-cache" --export "$out/frames" --output "$out/tube_to_bar_result.blend" 2>&1 |
  grep --line-buffered -E '^(autodt|batch_transfer)|Error|error|Traceback'
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then echo "main-job: batch transfer FAILED (exit $status)" >&2; exit "$status"; fi
echo "main-job: batch transfer took $(( $(date +%s) - start )) s"

sheet="$out/tube_to_bar_contact_sheet.png"
if "$build/bin/autodt" render --help >/dev/null 2>&1; then
  # Two rows of 8 frames (every 6th): the source animation and the transferred result.
  picks=(0001.obj 0007.obj 0013.obj 0019.obj 0025.obj 0031.obj 0037.obj 0043.obj)
  "$build/bin/autodt" render "${picks[@]/#/$out/frames/source/}" "${picks[@]/#/$out/frames/result/}" \
    --columns 8 --label "source: Tube (animation)" --label "transferred: Bar" --output "$sheet" >/dev/null
else
  echo "main-job: no contact sheet: this build has no 'autodt render'" >&2
  sheet=""
fi
echo "result .blend: $out/tube_to_bar_result.blend"
[ -n "$sheet" ] && echo "contact sheet: $sheet"
exit 0
