#!/usr/bin/env bash
# Frames per second of the add-on's live preview while the animation plays in a real Blender window
# (under xvfb-run): the sample scene at --detail 4 (an 8258-vertex Tube onto a 3890-vertex Bar), a
# tiny-preset model trained once through scripts/batch_transfer.py (kept in build/bench-preview/models),
# then blender_tests/bench_preview.py plays it with the preview off and on and prints a table.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
blender="${BLENDER:-blender}"
work="$build/bench-preview"
mkdir -p "$work"
bash "$root/scripts/package-addon.sh" >/dev/null
"$blender" --background --factory-startup --python-exit-code 1 --python "$root/scripts/make_sample_scenes.py" -- \
  --output "$work" --poses 12 --detail 4 | grep make_sample_scenes
scene="$work/tube_to_bar_x4.blend"
overrides=(vae.iterations=30 simnet.iterations=20 simnet.iterations2=10 gan.iterations=10)
"$blender" --background "$scene" --factory-startup --python "$root/scripts/batch_transfer.py" -- \
  --source Tube --target Bar --animation Tube --preset tiny "${overrides[@]/#/--set=}" --cache "$work/models" \
  --output "$work/transferred.blend" | grep -E "^autodt: (training|trained|using)"
echo "load: $(uptime | sed 's/.*load average/load average/')"
xvfb-run -a -s "-screen 0 1600x1000x24" "$blender" --factory-startup --enable-event-simulate --python-exit-code 1 \
  --python "$root/blender_tests/bench_preview.py" -- "$scene" "$work/models" 2>&1 |
  sed -n '/^live preview/,/^on /p'
