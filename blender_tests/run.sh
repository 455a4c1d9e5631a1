#!/usr/bin/env bash
# Runs every blender_tests/test_*.py in a fresh background Blender (the add-on from the build tree,
# packaged first) and prints "N passed, N failed"; exit status 1 when any failed.
# BLENDER_TESTS="test_a.py test_b.py" runs a subset. Tests named test_ui_*.py need a display and run
# under xvfb-run when it is installed (skipped otherwise); test_py_*.py run outside Blender in the
# Python the module was built for (Blender's: AUTODT_PYTHON, default /usr/bin/python3).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
blender="${BLENDER:-blender}"
bash "$root/scripts/package-addon.sh" >/dev/null || exit 1
log_dir="${AUTODT_BUILD_DIR:-$root/build}/blender_tests/logs"
mkdir -p "$log_dir"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
passed=0; failed=0; failures=()
cd "$root/blender_tests"
tests=${BLENDER_TESTS:-$(ls test_*.py)}
for t in $tests; do
  name=${t%.py}
  start=$(date +%s%N)
  if [[ $name == test_py_* ]]; then
    cmd=("${AUTODT_PYTHON:-/usr/bin/python3}" "$t")
  elif [[ $name == test_ui_* ]]; then
    if ! command -v xvfb-run >/dev/null; then echo "SKIP $name (no xvfb-run)"; continue; fi
    cmd=(xvfb-run -a -s "-screen 0 1600x1000x24" "$blender" --factory-startup --enable-event-simulate --python-exit-code 1 --python "$t")
  else
    cmd=("$blender" --background --factory-startup --python-exit-code 1 --python "$t")
  fi
  if timeout 900 "${cmd[@]}" >"$log_dir/$name.log" 2>&1; then
    passed=$((passed + 1)); status=ok
  else
    failed=$((failed + 1)); status=FAILED; failures+=("$name")
  fi
  ms=$((($(date +%s%N) - start) / 1000000))
  printf '%-7s %-28s %4d.%d s\n' "$status" "$name" $((ms / 1000)) $((ms % 1000 / 100))
  if [ $status = FAILED ]; then tail -n 40 "$log_dir/$name.log" | sed 's/^/    /'; fi
done
echo "blender tests: $passed passed, $failed failed${failures:+ (${failures[*]})}; logs in $log_dir"
[ "$failed" -eq 0 ]
