#!/usr/bin/env bash
# Installs the Debian 12 packages simready needs to build and test, and nothing when all are there.
# Idempotent and quiet when nothing is missing. Needs root (or sudo) only when something is missing.
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ make pkg-config
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev libtbb-dev
  libopenvdb-dev libboost-iostreams-dev libtet1.5-dev libsuitesparse-dev libopenblas0-pthread
  libtinygltf-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libstb-dev libgtest-dev libgmock-dev libbenchmark-dev python3-meshio chromium
)
PACKAGES+=("$@")  # extra packages for optional targets (e.g. make fuzz)

missing=()
for package in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

as_root=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    as_root=(sudo)
  else
    echo "install-deps: missing Debian packages: ${missing[*]}" >&2
    echo "install-deps: run 'make deps' as root (or install them with apt-get)" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
