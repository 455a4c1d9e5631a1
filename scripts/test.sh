#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs the GoogleTest suite through
# ctest and the Blender tests. Exit status non-zero when anything fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
(cd "${AUTODT_BUILD_DIR:-$root/build}" && ctest --output-on-failure -j "$(nproc)" --timeout 900)
if [ -x "$root/blender_tests/run.sh" ]; then
  bash "$root/blender_tests/run.sh"
fi
