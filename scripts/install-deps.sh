#!/usr/bin/env bash
# Installs pyre's build, test and validation dependencies from Debian 12's apt.
# Usage: scripts/install-deps.sh [--bench|--sanitize]   (--bench adds hyperfine, the plots'
# matplotlib and NanoVDB's headers for scripts/bench.sh nanovdb; --sanitize the clang-14 toolchain of scripts/sanitize.sh). Blender is always
# installed: the add-on's tests (label blender) render with it, and it is the simulate
# benchmark's peer (Mantaflow). Slurm and munge: the farm test (label slurm) starts a
# one-node cluster of its own on loopback.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libopenvdb-tools
  zlib1g-dev libblosc-dev
  libopenexr-dev libpng-dev
  libopenimageio-dev openimageio-tools
  libopencolorio-dev opencolorio-tools
  catch2 libcli11-dev libtomlplusplus-dev libfmt-dev
  libfreetype-dev fonts-dejavu-core
  povray blender
  slurm-wlm munge
)
[[ "${1:-}" == "--bench" ]] && packages+=(hyperfine python3-matplotlib libnanovdb-dev)
# The sanitizer build (scripts/sanitize.sh): clang-14, its sanitizer and libFuzzer
# runtimes (libclang-rt-14-dev is only a recommended package of clang-14: named here),
# its OpenMP runtime.
[[ "${1:-}" == "--sanitize" ]] && packages+=(clang-14 libclang-rt-14-dev libomp-14-dev libfuzzer-14-dev)

sudo=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update
$sudo apt-get install -y --no-install-recommends "${missing[@]}"
