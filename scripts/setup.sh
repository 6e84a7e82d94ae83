#!/usr/bin/env bash
# Installs every Debian 12 package wts needs to build, test and benchmark (the whole stack: one list for every
# folder; docs/dependencies.md says which folder uses what). Idempotent: when everything is already
# installed it only checks (no apt-get update, no network) and returns in about a second.
#
#   bash scripts/setup.sh            # build + test + bench dependencies
#   bash scripts/setup.sh --torch    # also Debian's python3-torch, only needed to regenerate reference fixtures
#   bash scripts/setup.sh --analysis # also python3-h5py + numpy, for the scripts that read datasets
#                                    #   (experiments/scripts/label_repeatability.py); flags combine
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git clang-format
  # geometry and sensing
  libcgal-dev libgmp-dev libmpfr-dev libembree-dev libtbb-dev libeigen3-dev liboctomap-dev libpng-dev
  # robot, collision, physics, planning
  liburdfdom-dev liburdfdom-headers-dev libfcl-dev libccd-dev libbullet-dev libompl-dev libboost-filesystem-dev
  liborocos-kdl-dev libkdl-parser-dev
  # optimisation
  libceres-dev coinor-libipopt-dev
  # files, CLI, configs
  libhdf5-dev nlohmann-json3-dev libcli11-dev libyaml-cpp-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)
for flag in "$@"; do
  case "$flag" in
    --torch) PACKAGES+=(python3-torch python3-numpy) ;;
    --analysis) PACKAGES+=(python3-h5py python3-numpy) ;;
    *) echo "setup: unknown option $flag (expected --torch or --analysis)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then missing+=("$p"); fi
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
