#!/usr/bin/env bash
# Installs every Debian package that Vagus needs to build, test and run its demo.
# Idempotent and quiet: it only calls apt-get when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libgtest-dev libgmock-dev libbenchmark-dev
  libpugixml-dev libboost1.74-dev libssl-dev nlohmann-json3-dev libglm-dev libyaml-cpp-dev
  libglfw3-dev libtinygltf-dev libstb-dev libcli11-dev libmeshoptimizer-dev
  libegl-dev libgl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libgbm1 mesa-utils-bin
  glslang-tools
  libturbojpeg0-dev libpng-dev zlib1g-dev
  ffmpeg
  libxml2-utils
  xvfb xauth chromium
  libespeak-ng-dev espeak-ng-data
  liblo-dev liblo-tools
  python3 curl ccache
  clang-14 libclang-rt-14-dev
  activemq default-jre-headless python3-stomp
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

# The control panel's browser test drives Debian's chromium through playwright-core, which
# needs Node.js 20 or later. Debian 12's own nodejs is 18: it is installed when no node is
# there at all, and the browser test then says that it was skipped and why.
if ! command -v node >/dev/null 2>&1; then
  echo "vagus setup: installing nodejs npm"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
# The Node.js test packages: the panel's browser test (tests/web) and the expression judge
# (tests/perception: face-api on the tfjs WASM backend, with its model weights).
for pkg in "$root/tests/web" "$root/tests/perception"; do
  if command -v npm >/dev/null 2>&1 && [ -f "$pkg/package-lock.json" ]; then
    # npm ci only when the lock file changed since the last install.
    stamp="$pkg/node_modules/.vagus-lock"
    if [ ! -f "$stamp" ] || ! cmp -s "$pkg/package-lock.json" "$stamp"; then
      echo "vagus setup: npm ci in tests/$(basename "$pkg")"
      (cd "$pkg" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error >/dev/null)
      cp "$pkg/package-lock.json" "$stamp"
    fi
  fi
done
