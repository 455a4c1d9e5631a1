#!/usr/bin/env bash
# Fuzzes autodt's readers of untrusted files with libFuzzer under AddressSanitizer and
# UndefinedBehaviorSanitizer: the mesh readers (OBJ, OFF, PLY, STL), the .npy reader, the .lfd
# reader and the model manifest's reader.
#
#   bash scripts/fuzz.sh SECONDS [TARGET...]     # default: every target, SECONDS each, one at a time
#   FUZZ_PARALLEL=1 bash scripts/fuzz.sh SECONDS  # all targets at once (they share the cores)
#
# Builds with clang-14 in its own folder (build-fuzz/, or $AUTODT_FUZZ_BUILD_DIR), installing
# clang-14 and libclang-rt-14-dev first when they are missing (not part of scripts/install-deps.sh:
# fuzzing is not in CI). Seeds are written by autodt-fuzz-seeds (small files made by the program);
# each target's corpus grows in build-fuzz/corpus/TARGET between runs. Prints one row per target:
# seconds, executions, corpus size, crashes; a crash's input is kept in build-fuzz/crashes/ and its
# report in build-fuzz/logs/TARGET.log. Exit status 1 when any target crashed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${1:-}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: bash scripts/fuzz.sh SECONDS [TARGET...]" >&2
  exit 2
fi
shift
all_targets=(fuzz_mesh_obj fuzz_mesh_off fuzz_mesh_ply fuzz_mesh_stl fuzz_npy fuzz_lfd fuzz_manifest)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")

# Optional install of the fuzzing toolchain.
need=()
command -v clang++-14 >/dev/null || need+=(clang-14)
ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || need+=(libclang-rt-14-dev)
if [ ${#need[@]} -gt 0 ]; then
  echo "fuzz: installing ${need[*]}"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

flags="-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
if [ ! -f "$build/CMakeCache.txt" ]; then
  CCACHE_BASEDIR="$root" cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DAUTODT_FUZZ=ON -DAUTODT_BUILD_TESTS=OFF -DAUTODT_BUILD_PYTHON=OFF >/dev/null
fi
CCACHE_BASEDIR="$root" cmake --build "$build" -j "$(nproc)" --target "${targets[@]}" autodt-fuzz-seeds -- --no-print-directory |
  grep -v -E '^\[ *[0-9]+%\] (Built target|Linking)' || true
for t in "${targets[@]}" autodt-fuzz-seeds; do
  [ -x "$build/bin/$t" ] || { echo "fuzz: $t was not built" >&2; exit 1; }
done

rm -rf "$build/seeds"
ASAN_OPTIONS=detect_leaks=0 "$build/bin/autodt-fuzz-seeds" "$build/seeds" >/dev/null
seed_folder() {
  case "$1" in
    fuzz_mesh_*) echo "$build/seeds/${1#fuzz_mesh_}" ;;
    fuzz_npy) echo "$build/seeds/npy" ;;
    fuzz_lfd) echo "$build/seeds/lfd" ;;
    fuzz_manifest) echo "$build/seeds/manifest" ;;
  esac
}

mkdir -p "$build/corpus" "$build/crashes" "$build/logs"
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
printf '%-16s %8s %12s %8s %8s\n' target seconds executions corpus crashes
# fuzz_one TARGET: runs one target for SECONDS, then prints its row (and any crash) into its report.
fuzz_one() {
  local t=$1 corpus="$build/corpus/$1" log="$build/logs/$1.log" before after start elapsed status runs crashes
  mkdir -p "$corpus"
  before=$(ls "$build/crashes" | grep -c "^$t-" || true)
  start=$(date +%s)
  # -malloc_limit_mb: an allocation the input makes larger than this is a finding (unbounded resources).
  set +e
  "$build/bin/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 \
    -print_final_stats=1 -artifact_prefix="$build/crashes/$t-" "$corpus" "$(seed_folder "$t")" >"$log" 2>&1
  status=$?
  set -e
  elapsed=$(( $(date +%s) - start ))
  runs=$( (grep -ao 'stat::number_of_executed_units: *[0-9]*' "$log" || true) | grep -o '[0-9]*$' | tail -1)
  [ -z "$runs" ] && runs=$( (grep -ao '^#[0-9]*' "$log" || true) | tail -1 | tr -d '#')
  after=$(ls "$build/crashes" | grep -c "^$t-" || true)
  crashes=$((after - before))
  [ "$status" -ne 0 ] && [ "$crashes" -eq 0 ] && crashes=1
  {
    printf '%-16s %8s %12s %8s %8s\n' "$t" "$elapsed" "${runs:-?}" "$(ls "$corpus" | wc -l)" "$crashes"
    if [ "$crashes" -ne 0 ]; then
      (grep -a -m3 -E 'ERROR: |runtime error|SUMMARY' "$log" || true) | sed 's/^/    /'
      ls "$build/crashes" | grep "^$t-" | sed "s|^|    input: $build/crashes/|" || true
      echo "    report: $log"
    fi
  } >"$build/logs/$t.row"
  [ "$crashes" -eq 0 ]
}
failed=0
if [ "${FUZZ_PARALLEL:-0}" = 1 ]; then
  pids=()
  for t in "${targets[@]}"; do fuzz_one "$t" & pids+=($!); done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
else
  for t in "${targets[@]}"; do fuzz_one "$t" || failed=1; done
fi
for t in "${targets[@]}"; do cat "$build/logs/$t.row"; done
exit "$failed"
