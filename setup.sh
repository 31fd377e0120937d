#!/usr/bin/env bash
# setup.sh — install the Debian 12 packages epinet needs (idempotent: only what is missing).
# Usage: ./setup.sh            (as root, or with sudo available)
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev          # linear algebra
  libmujoco-dev libqhull-dev   # MuJoCo 2.2.2 C API (its CMake config needs the qhull headers)
  libosmesa6-dev         # offscreen rendering without a display or GPU
  nlohmann-json3-dev     # JSON configs and results
  libcli11-dev           # command-line parsing
  libgtest-dev libgmock-dev   # unit tests
  libbenchmark-dev       # benchmarks
  libpng-dev             # PNG frames
  ffmpeg                 # MP4 video
  python3 python3-numpy python3-matplotlib   # plots and the NumPy benchmark peer
  pybind11-dev python3-dev   # the Python module epinet (src/epinet/python)
  python3-pytest             # its tests (tests/python)
  python3-nbconvert python3-ipykernel   # the tutorial notebook, executed headless (examples/tutorial.ipynb)
  chromium                   # headless browser: the report.html test (tests/report)
  python3-scipy libopenblas0-pthread   # bench/peer.py: the SciPy peer (qr_multiply, gelsy) on an optimised BLAS
  slurm-wlm munge            # tests/slurm: a private localhost Slurm runs the epinet sweep --slurm test
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
echo "setup.sh: done"
