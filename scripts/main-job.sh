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
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$root/scripts/make_sample_scenes.py" 2>&1 | grep '^make_sample_scenes' || true
scene="$root/sample_scenes/tube_to_bar.blend"
test -f "$scene" || { echo "main-job: the sample scene was not made" >&2; exit 1; }

mkdir -p "$out"
rm -rf "$out/frames"
start=$(date +%s)
"$blender" --background "$scene" --factory-startup --python "$root/scripts/batch_transfer.py" -- \
  --source Tube --target Bar --animation Tube --preset "${AUTODT_PRESET:-fast}" --seed 1 \
  --cache "$build/model-cache" --export "$out/frames" --output "$out/tube_to_bar_result.blend" 2>&1 |
  grep --line-buffered -E '^(autodt|batch_transfer)|Error|error' || true
status=${PIPESTATUS[0]}
if [ "$status" -ne 0 ]; then echo "main-job: batch transfer FAILED (exit $status)" >&2; exit "$status"; fi
echo "main-job: batch transfer took $(( $(date +%s) - start )) s"

sheet="$out/tube_to_bar_contact_sheet.png"
if "$build/bin/autodt" render --help >/dev/null 2>&1; then
  "$build/bin/autodt" render --rows "$out/frames/source" "$out/frames/result" --output "$sheet"
else
  echo "main-job: no contact sheet: this build has no 'autodt render'" >&2
  sheet=""
fi
echo "result .blend: $out/tube_to_bar_result.blend"
[ -n "$sheet" ] && echo "contact sheet: $sheet"
exit 0
