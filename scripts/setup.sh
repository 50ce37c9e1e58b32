#!/usr/bin/env bash
# Installs the Debian packages FlowMotion needs, and only those that are missing (fast when none is).
set -euo pipefail

PACKAGES=(
  cmake g++ make
  libtorch-dev             # LibTorch 1.13 (CPU)
  libgloo-dev              # Gloo headers, for LibTorch's ProcessGroupGloo (data-parallel training)
  libopenblas0-openmp      # without it LibTorch runs on the reference BLAS, ~35x slower
  libtcmalloc-minimal4     # preloaded for training: glibc malloc page-faults on large batches
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3-setuptools python3-wheel python3-venv python3-pip
  python3-torch            # benchmarks compare against a PyTorch-eager loop
  python3-matplotlib python3-tqdm
  python3-flake8           # make lint-python
  clang-format             # make lint-cpp
  libopenexr-dev openexr   # OpenEXR library and exrheader
  libgtest-dev
  blender
  assimp-testmodels        # CMU motion capture as BVH, real data for import tests
)

missing=()
for package in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$package")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install packages" >&2; exit 1; }
  SUDO=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
