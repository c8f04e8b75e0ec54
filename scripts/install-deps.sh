#!/usr/bin/env bash
# Installs every Debian package cellfield needs to build, test and plot.
set -euo pipefail
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
PKGS=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev libfftw3-dev libgsl-dev libcgal-dev libgmp-dev libmpfr-dev
  libhdf5-dev libtiff-dev libpng-dev
  libvtk9-dev
  libgtest-dev libgmock-dev
  libcli11-dev libtoml11-dev nlohmann-json3-dev libfmt-dev
  python3 python3-numpy python3-matplotlib python3-h5py
  pybind11-dev python3-dev python3-pytest
  libopenmpi-dev openmpi-bin
)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${PKGS[@]}"
