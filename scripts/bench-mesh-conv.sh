#!/usr/bin/env bash
# Mesh convolution kernels: ms per call of one fused 9 -> 9 layer (the VAE's and the CycleGAN's
# layers, most of their training time), forward and backward (input and weight gradients), on a
# [32, #V, 9] batch over the crane's connectivity (10,002 vertices), with each kernel family this
# CPU runs (portable, avx2, avx512), on 1 and 2 threads.
#
#   bash scripts/bench-mesh-conv.sh [--batch B] [--calls N] [MESH]
#
# "fastest" is the least disturbed of the N calls, "median" the typical one; on a shared machine
# both grow with the load, printed before and after (rerun when it was high). OMP_WAIT_POLICY is
# passive unless set, as autodt sets it for training.
set -euo pipefail
source "$(dirname "$0")/bench-env.sh"
args=()
mesh=""
while [ $# -gt 0 ]; do
  case "$1" in
    --batch|--calls) args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    -*) echo "bench-mesh-conv: unknown argument $1" >&2; exit 2 ;;
    *) mesh=$1; shift ;;
  esac
done
bench="$build/bin/autodt-vcgan-bench"
[ -x "$bench" ] || bash "$root/scripts/build.sh" >/dev/null
if [ -z "$mesh" ]; then
  bash "$root/../shared/data/unpack.sh" "$build/data" crane >/dev/null
  mesh="$build/data/crane/mesh_0000.obj"
fi
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
echo "mesh convolution kernels, $(nproc) cores, OMP_WAIT_POLICY $OMP_WAIT_POLICY; load before: $(cut -d' ' -f1-3 /proc/loadavg)"
"$bench" kernels "$mesh" "${args[@]}"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
