#!/usr/bin/env bash
# Installs the Debian packages penumbra needs, only those that are missing.
# Uses sudo when not root. Safe to run repeatedly (a no-op when all are present).
set -euo pipefail
PKGS=(build-essential cmake pkg-config
      libjansson-dev libopenexr-dev libpng-dev libcmocka-dev
      libcgal-dev libgmp-dev libmpfr-dev
      libopenimageio-dev openimageio-tools python3-openimageio
      python3-numpy python3-scipy python3-matplotlib
      fonts-dejavu-core povray blender libembree-dev clang libclang-rt-14-dev valgrind
      openmpi-bin libopenmpi-dev python3-mpi4py)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
