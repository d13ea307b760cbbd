#!/usr/bin/env bash
# Installs every Debian 12 package haulsim needs (idempotent, no prompts), then
# configures and builds a Release build into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config
  libhdf5-dev libtomlplusplus-dev libcli11-dev libceres-dev libeigen3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-h5py python3-numpy python3-matplotlib
  chromium  # headless: tests/cli/report_test.sh renders scripts/report.py pages
  openmpi-bin libopenmpi-dev
  libncurses-dev  # haulsim drive: the driver's desk
  tmux            # tests/cli/drive_tmux_test.sh drives it on a terminal
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# the MPI sweep runner is built by default (set HAULSIM_CMAKE_ARGS=-DHAULSIM_WITH_MPI=OFF to skip)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHAULSIM_WITH_MPI=ON ${HAULSIM_CMAKE_ARGS:-}
cmake --build build -j "$(nproc)"
