#!/usr/bin/env bash
# Renders the stills of docs/images (neutral, happiness front and three-quarter, fear) with
# vagus-render, each with its JSON sidecar; docs/RENDERING.md says what they show.
# Usage: scripts/docs-images.sh [build-dir]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
render="$build/tools/vagus_render/vagus-render"
if [ ! -x "$render" ]; then
  echo "docs-images: $render is missing (bash scripts/build.sh first)" >&2
  exit 1
fi
out="$root/docs/images"
mkdir -p "$out"
happy=(--au 6=1 --au 12=1 --effector skinTone=0.85 --effector pupil=0.4)
fear=(--au 1=0.75 --au 2=0.75 --au 4=0.75 --au 5=0.75 --au 7=0.75 --au 20=0.38 --au 26=0.75
      --effector skinTone=0.15 --effector pupil=0.85)
"$render" --still 0 -o "$out/neutral.png" --size 1280x720
"$render" --still 0 -o "$out/happiness.png" --size 1280x720 "${happy[@]}"
"$render" --still 0 -o "$out/happiness_three_quarter.png" --size 1280x720 --view three-quarter "${happy[@]}"
"$render" --still 0 -o "$out/fear.png" --size 1280x720 "${fear[@]}"
echo "docs-images: wrote $out/{neutral,happiness,happiness_three_quarter,fear}.png and their sidecars"
