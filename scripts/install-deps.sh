#!/usr/bin/env bash
# Installs the Debian 12 packages autodt needs to build, test and run; quiet and quick when nothing
# is missing. Needs root (or sudo) only when something must be installed.
set -euo pipefail

packages=(
  build-essential cmake ccache pkg-config
  libeigen3-dev libopenmesh-dev nlohmann-json3-dev
  libtorch-dev libopenblas0-openmp
  libosmesa6-dev zlib1g-dev
  pybind11-dev python3-dev
  libgtest-dev
  blender xvfb xauth
  python3-numpy python3-distributed
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root to install: ${missing[*]}" >&2; exit 1; }
  sudo=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
