#!/usr/bin/env bash
# Renders the stills of docs/images with vagus-render, each with its JSON sidecar:
#   neutral (front, three-quarter, profile), the six basic-emotion bundles at full amount with
#   consistent autonomic signs (front), happiness three-quarter, and fear with its Figure 6 AUs;
#   and docs/images/emotions.png, the neutral face and the six bundles side by side (the montage
#   needs pngjs from tests/perception: scripts/setup.sh installs it).
# docs/RENDERING.md says what they show.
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
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
happy=(--au 6=1 --au 12=1 --effector skinTone=0.85 --effector pupil=0.4)
fear=(--au 1=0.75 --au 2=0.75 --au 4=0.75 --au 5=0.75 --au 7=0.75 --au 20=0.38 --au 26=0.75
      --effector skinTone=0.15 --effector pupil=0.85)
"$render" --still 0 -o "$out/neutral.png" --size 1280x720 -q
"$render" --still 0 -o "$out/neutral_three_quarter.png" --size 1280x720 --view three-quarter -q
"$render" --still 0 -o "$out/neutral_profile.png" --size 1280x720 --view profile -q
"$render" --still 0 -o "$out/happiness_three_quarter.png" --size 1280x720 --view three-quarter "${happy[@]}" -q
"$render" --still 0 -o "$out/fear.png" --size 1280x720 "${fear[@]}" -q
for emotion in happiness sadness surprise fear anger disgust; do
  cat >"$work/$emotion.bml" <<EOF
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0"
     id="docs_$emotion" characterId="vagus">
  <gazeShift id="look" target="camera" influence="EYES" vg:blinkRate="0" vg:fixation="1"
             start="0" end="0.25"/>
  <vg:emotion id="e" name="$emotion" amount="1" ans="consistent" start="0" attackPeak="1"
              relax="599" end="600"/>
</bml>
EOF
  # The settled autonomic signs: skin tone and sclera follow with time constants of 2-5 s.
  "$render" "$work/$emotion.bml" --still 30 -o "$out/emotion_$emotion.png" --size 1280x720 -q
done
if [ -d "$root/tests/perception/node_modules/pngjs" ] && command -v node >/dev/null 2>&1; then
  # The sheet from half-size renders of the same stills.
  "$render" --still 0 -o "$work/neutral.png" --size 640x360 --no-sidecar -q
  small=("$work/neutral.png=NEUTRAL")
  for emotion in happiness sadness surprise fear anger disgust; do
    "$render" "$work/$emotion.bml" --still 30 -o "$work/emotion_$emotion.png" --size 640x360 --no-sidecar -q
    small+=("$work/emotion_$emotion.png=$emotion")
  done
  node "$root/tests/perception/montage.mjs" "$out/emotions.png" 4 "${small[@]}"
else
  echo "docs-images: no pngjs (scripts/setup.sh installs it): emotions.png not made" >&2
fi
echo "docs-images: wrote the stills, their sidecars and emotions.png in $out"
