#!/usr/bin/env bash
# Installs the Debian packages gisfluid needs, only those that are missing.
# Sourced by scripts/run.sh and scripts/test.sh; safe to run again.
set -euo pipefail
GISFLUID_PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libgdal-dev gdal-bin
  libopenscenegraph-dev openscenegraph libosmesa6-dev libegl-dev libx11-dev zlib1g-dev fonts-dejavu-core
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xdotool imagemagick python3 python3-numpy python3-matplotlib
  ffmpeg glslang-tools
)
missing=()
for p in "${GISFLUID_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "gisfluid: installing Debian packages: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
