#!/usr/bin/env bash
# Installs cavern's build and test dependencies from Debian 12 packages only.
# Idempotent: packages already present are not touched; apt runs only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libbullet-dev libeigen3-dev libboost-dev liboctomap-dev libfcl-dev libassimp-dev
  libnanoflann-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libopenvdb-dev libboost-iostreams-dev libtbb-dev libpng-dev
  libegl-dev libgles-dev libgl-dev libgl1-mesa-dri libegl-mesa0
  ffmpeg python3 python3-matplotlib python3-numpy parallel
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "cavern: all ${#packages[@]} Debian packages present"
  exit 0
fi

echo "cavern: installing ${#missing[@]} Debian packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "cavern: dependencies installed"
