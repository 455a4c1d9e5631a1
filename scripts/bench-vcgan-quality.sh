#!/usr/bin/env bash
# VC-GAN network quality against the paper's figures:
#  - VAE on unseen shapes (Table 3: Horse 0.0117, SCAPE 0.0486): train on half of a set, reconstruct
#    the other half. horse-gallop is one 24-frame cycle recorded twice, so beside the paper's random
#    split it is also split by pose (both copies of a pose held out).
#  - SimNet mean relative error on unseen pairs (the paper: 8.02%), from a training run's manifest.
# Environment: REPEATS (default 3), THREADS (default all cores), PRESET (default fast); extra
# arguments go to autodt-vcgan-bench (e.g. --set vae.iterations=800).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${AUTODT_BUILD_DIR:-$root/build}"
bench="$build/bin/autodt-vcgan-bench"
repeats=${REPEATS:-3}
threads=${THREADS:-$(nproc)}
preset=${PRESET:-fast}
[ -x "$bench" ] || bash "$root/scripts/build.sh" >/dev/null
data="$build/data"
bash "$root/../shared/data/unpack.sh" "$data" horse-gallop scape >/dev/null
echo "load: $(uptime | sed 's/.*load average: //')"
echo; echo "== VAE, horse-gallop, random half split (paper: Horse 0.0117)"
"$bench" vae "$data/horse-gallop" --split random --repeats "$repeats" --threads "$threads" --preset "$preset" "$@"
echo; echo "== VAE, horse-gallop, split by pose (24 poses, half held out with both copies)"
"$bench" vae "$data/horse-gallop" --split pose --period 24 --repeats "$repeats" --threads "$threads" --preset "$preset" "$@"
echo; echo "== VAE, scape, random half split (paper: SCAPE 0.0486)"
"$bench" vae "$data/scape" --split random --repeats "$repeats" --threads "$threads" --preset "$preset" "$@"

echo; echo "== SimNet relative error on unseen pairs (paper: 8.02%), synthetic quadrupeds"
work=$(mktemp -d /tmp/autodt-bench-quality.XXXXXX)
trap 'rm -rf "$work"' EXIT
"$build/bin/autodt" generate quadrupeds --output "$work/q" --train 50 --test 10 --seed 1 >/dev/null
"$build/bin/autodt" train --source "$work/q/source_train" --target "$work/q/target_train" --model "$work/m" \
  --preset "$preset" --threads "$threads" --json >/dev/null
python3 - "$work/m/manifest.json" <<'PY'
import json, sys
v = json.load(open(sys.argv[1]))["stages"]["simnet"]["values"]
print(f"SimNet mean relative error: training pairs {100 * v['train_rel_error']:.2f}%, unseen pairs {100 * v['val_rel_error']:.2f}%")
PY
