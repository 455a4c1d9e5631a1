#!/usr/bin/env bash
# Configures (once) and builds everything into build/ (Release): the library, build/bin/autodt, the
# tests and the Python module. Incremental: a second run with nothing changed takes seconds.
# Extra arguments go to CMake at configure time (e.g. -DAUTODT_BUILD_TESTS=OFF).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
# Worktrees and fresh clones share ccache hits when paths are taken relative to the checkout.
export CCACHE_BASEDIR="$root"
jobs=$(nproc)
if [ ! -f "$build/CMakeCache.txt" ] || [ $# -gt 0 ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
fi
set +e
cmake --build "$build" -j "$jobs" -- --no-print-directory 2>&1 |
  grep --line-buffered -v -E '^\[ *[0-9]+%\] (Built target|Linking)'
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then echo "build: FAILED" >&2; exit "$status"; fi
echo "build: ok ($build/bin/autodt)"
