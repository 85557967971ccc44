#!/usr/bin/env bash
# Reproduces Figures 2 and 3 of Tisserand et al. (IVA 2020): the effects of the autonomic
# tones on a neutral face (no Action Unit active), at their extremes, and the same with the
# eyes magnified.
#
# Renders the three BML files of examples/figure2/ with vagus-render (same character, seed
# and size; a still at a time when skin tone, sclera, pupil and sweat have settled) twice:
# the face from chin to upper forehead (Figure 2) and both eyes close up (Figure 3). Writes
# each still and its sidecar into docs/images/figure2/ (face_<condition>.png,
# eyes_<condition>.png) and assembles them, left to right as in the paper, into
# docs/images/figure2.png and docs/images/figure3.png:
#
#   high sympathetic           neutral                    high parasympathetic
#   S = 100, P = 0             S = 0, P = 0               S = 0, P = 100
#
# Usage: scripts/figure2.sh [build-dir]   (default: build/, built with scripts/build.sh
# when vagus-render is missing there)
# Environment: FIGURE2_SIZE (edge of each face still and width of each eye still in pixels,
# default 640; the eye stills are half as high), FIGURE2_TIME (the stills' time in seconds,
# default 30), FIGURE2_SEED (default 1), FIGURE2_CHARACTER (vagus-render --character, default
# ICT-FaceKit when found), FIGURE2_ZOOM and FIGURE2_TARGET (the face: vagus-render --zoom and
# --target, default 1.15 times closer aimed at 0,0.012,0.055 m, between the eyes and the
# nose, the camera of scripts/figure6.sh), FIGURE3_ZOOM and FIGURE3_TARGET (the eyes: default
# 4.2 times closer aimed at 0,0.035,0.08 m, between the eyes), FIGURE2_OUT (default
# docs/images), FIGURE2_NO_BUILD=1 (fail instead of building when vagus-render is missing).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fig=figure2.sh fig_env=FIGURE2
source "$root/scripts/figure-common.sh"
build="${1:-$root/build}"
size="${FIGURE2_SIZE:-640}"
eyes_height=$(( (size / 2 + 1) / 2 * 2 ))  # even, for the montage
time="${FIGURE2_TIME:-30}"
seed="${FIGURE2_SEED:-1}"
zoom="${FIGURE2_ZOOM:-1.15}"
target="${FIGURE2_TARGET:-0,0.012,0.055}"
eyes_zoom="${FIGURE3_ZOOM:-4.2}"
eyes_target="${FIGURE3_TARGET:-0,0.035,0.08}"
outdir="${FIGURE2_OUT:-$root/docs/images}"
render="$build/tools/vagus_render/vagus-render"

figure_tools "$build" "$render"
figure_need ffmpeg "for the montages"

# Left to right, as the paper's tiers.
conditions=(sympathetic neutral parasympathetic)
figure_character_args

mkdir -p "$outdir/figure2"
outdir="$(cd "$outdir" && pwd)"
cd "$root"  # sidecars name the BML file relative to the repository
for c in "${conditions[@]}"; do
  "$render" "examples/figure2/$c.bml" "${character_args[@]}" \
    --still "$time" --size "${size}x${size}" --seed "$seed" --view front \
    --zoom "$zoom" --target "$target" \
    -o "$outdir/figure2/face_$c.png" -q
  echo "figure2.sh: $outdir/figure2/face_$c.png"
  "$render" "examples/figure2/$c.bml" "${character_args[@]}" \
    --still "$time" --size "${size}x${eyes_height}" --seed "$seed" --view front \
    --zoom "$eyes_zoom" --target "$eyes_target" \
    -o "$outdir/figure2/eyes_$c.png" -q
  echo "figure2.sh: $outdir/figure2/eyes_$c.png"
done

# 1x3 montages.
for kind in face eyes; do
  figure=figure2
  if [ "$kind" = eyes ]; then figure=figure3; fi
  tiles=()
  for c in "${conditions[@]}"; do tiles+=("$outdir/figure2/${kind}_$c.png"); done
  figure_montage "$outdir/$figure.png" "[0][1][2]hstack=inputs=3" "${tiles[@]}"
done

# The montages' own sidecars: which still is where, and how they were made.
sidecar() {  # figure number, tile prefix, height, zoom, target
  figure_write "$outdir/figure$1.json" <<JSON
{
  "format": "vagus-figure",
  "figure": "Tisserand et al. (IVA 2020), Figure $1",
  "image": {"file": "figure$1.png", "width": $((3 * size)), "height": $3},
  "layout": {
    "rows": ["neutral face (no Action Unit)"],
    "columns": ["high sympathetic", "neutral", "high parasympathetic"],
    "tiles": [
      {"row": 0, "column": 0, "still": "figure2/$2_sympathetic.png", "sympathetic": 100, "parasympathetic": 0},
      {"row": 0, "column": 1, "still": "figure2/$2_neutral.png", "sympathetic": 0, "parasympathetic": 0},
      {"row": 0, "column": 2, "still": "figure2/$2_parasympathetic.png", "sympathetic": 0, "parasympathetic": 100}
    ]
  },
  "time": $time,
  "seed": $seed,
  "camera": {"view": "front", "zoom": $4, "target": [$5]},
  "source": "examples/figure2/",
  "sidecars": "figure2/$2_<condition>.json"
}
JSON
  }
sidecar 2 face "$size" "$zoom" "$target"
sidecar 3 eyes "$eyes_height" "$eyes_zoom" "$eyes_target"
echo "figure2.sh: $outdir/figure2.png"
echo "figure2.sh: $outdir/figure3.png"
