# Sourced by the benchmark scripts: the build they use and the options they share.
# Environment: AUTODT_BUILD_DIR, PRESET (default fast), THREADS (default all cores), SEED (default 0).
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
bin="$build/bin/autodt"
preset=${PRESET:-fast}
threads=${THREADS:-$(nproc)}
seed=${SEED:-0}
