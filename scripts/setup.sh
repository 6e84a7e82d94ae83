#!/usr/bin/env bash
# Installs every Debian 12 package wts needs to build, test and benchmark (the whole stack: one list for every
# folder; docs/dependencies.md says which folder uses what), then the viewer's npm packages (three.js and
# playwright-core, pinned in viewer/package-lock.json) into viewer/node_modules. Idempotent: when everything
# is already installed it only checks (no apt-get update, no network) and returns in about a second.
#
#   bash scripts/setup.sh            # build + test + bench dependencies
#   bash scripts/setup.sh --torch    # also Debian's python3-torch, only needed to regenerate reference fixtures
#   bash scripts/setup.sh --analysis # also python3-h5py + numpy, for the scripts that read datasets
#                                    #   (experiments/scripts/label_repeatability.py); flags combine
set -euo pipefail

PACKAGES=(
  # toolchain (clang, its sanitizer and libFuzzer runtimes and llvm-symbolizer: the debug-sanitize preset)
  build-essential cmake ninja-build ccache pkg-config git clang-format clang libclang-rt-14-dev llvm
  # geometry and sensing
  libcgal-dev libgmp-dev libmpfr-dev libembree-dev libtbb-dev libeigen3-dev liboctomap-dev libpng-dev
  # robot, collision, physics, planning
  liburdfdom-dev liburdfdom-headers-dev libfcl-dev libccd-dev libbullet-dev libompl-dev libboost-filesystem-dev
  liborocos-kdl-dev libkdl-parser-dev libassimp-dev
  # optimisation
  libceres-dev coinor-libipopt-dev
  # files, CLI, configs
  libhdf5-dev nlohmann-json3-dev libcli11-dev libyaml-cpp-dev
  # more than one process: mpirun -n N wts collect|eval|train
  libopenmpi-dev openmpi-bin
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # the viewer's browser test (tests/viewer): headless Chromium driven by playwright-core
  chromium
  # the experiment scripts' tables and figures (experiments/scripts/tables.py)
  python3 python3-matplotlib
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
else
  echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "setup: packages done"
fi

# The viewer's npm packages: reinstalled from the lock only when three.js or playwright-core is missing or
# not the locked version. Never downloads browsers: the browser test uses Debian's /usr/bin/chromium.
VIEWER="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/viewer"
locked_version() { # the version package-lock.json records for node_modules/$1
  sed -n "/\"node_modules\/$1\": {/,/}/s/.*\"version\": \"\([^\"]*\)\".*/\1/p" "$VIEWER/package-lock.json" | head -n 1
}
installed_version() { # the version in viewer/node_modules/$1/package.json, empty when absent
  if [[ -f "$VIEWER/node_modules/$1/package.json" ]]; then
    sed -n 's/^  "version": "\([^"]*\)".*/\1/p' "$VIEWER/node_modules/$1/package.json" | head -n 1
  fi
}
stale=()
for pkg in three playwright-core; do
  wanted="$(locked_version "$pkg")"
  if [[ -z "$wanted" ]]; then
    echo "setup: $VIEWER/package-lock.json has no node_modules/$pkg entry" >&2
    exit 2
  fi
  if [[ "$(installed_version "$pkg")" != "$wanted" ]]; then stale+=("$pkg@$wanted"); fi
done
if ((${#stale[@]} == 0)); then
  echo "setup: viewer npm packages present (three, playwright-core as in viewer/package-lock.json)"
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  echo "setup: npm not found (needed for ${stale[*]} in viewer/; install Node.js 20 and npm)" >&2
  exit 2
fi
echo "setup: installing the viewer's npm packages ${stale[*]} into $VIEWER/node_modules"
npm ci --prefix "$VIEWER" --no-audit --no-fund --loglevel=error
echo "setup: done"
