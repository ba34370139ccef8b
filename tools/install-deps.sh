#!/usr/bin/env bash
# Installs every Debian 12 package that memtirl's build, tests, launch script
# and lcm-spy need, then the Python tests' venv (.venv, tools/python-venv.sh,
# pip from PyPI). Idempotent: when all packages are present and the venv is
# complete it changes nothing and does not touch the network. Needs root (or
# sudo) only when a Debian package is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev
  libeigen3-dev libode-dev liboctomap-dev libsuitesparse-dev
  libgtest-dev libbenchmark-dev
  default-jdk-headless libjchart2d-java
  xvfb octovis gnuplot-nox
  libssl-dev libsodium-dev zlib1g-dev
  procps psmisc python3 python3-venv python3-dev
  clang-14 libclang-rt-14-dev
  libpng-dev libfreetype-dev fonts-dejavu-core ffmpeg
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The Python package's tests run in a venv with pip packages from PyPI.
python_venv() { bash "$(dirname "${BASH_SOURCE[0]}")/python-venv.sh"; }

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  python_venv
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "install-deps: missing ${missing[*]}; run as root to install them" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
python_venv
