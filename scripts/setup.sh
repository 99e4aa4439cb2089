#!/usr/bin/env bash
# Installs every Debian package libidmp needs. Idempotent: skips apt entirely when all are present.
set -euo pipefail
PKGS=(build-essential cmake ninja-build pkg-config git
      libeigen3-dev libembree-dev libtbb-dev libnanoflann-dev libfcl-dev libccd-dev libompl-dev
      libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
      libpng-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
      pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
      liboctomap-dev libdynamicedt3d-dev clang libclang-rt-14-dev ccache)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
