#!/usr/bin/env bash
# Installs every Debian package that Vagus needs to build, test and run its demo.
# Idempotent and quiet: it only calls apt-get when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libgtest-dev libgmock-dev libbenchmark-dev
  libpugixml-dev libasio-dev nlohmann-json3-dev libglm-dev
  libglfw3-dev libtinygltf-dev libstb-dev
  libegl-dev libgl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libgbm1 mesa-utils-bin
  glslang-tools
  libturbojpeg0-dev libpng-dev zlib1g-dev
  ffmpeg
  libxml2-utils
  xvfb xauth
  libespeak-ng-dev espeak-ng-data
  python3 curl
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "vagus setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
