#!/usr/bin/env bash
# Reproduces Figure 6 of Tisserand et al. (IVA 2020): autonomic signs consistent versus
# inconsistent with the musculoskeletal expression of happiness and fear.
#
# Renders the four BML files of examples/figure6/ with vagus-render (same character, seed,
# camera and size; a still at a time when skin tone, sclera, pupil and sweat have settled),
# writes each still and its sidecar into docs/images/figure6/, and assembles them into
# docs/images/figure6.png, a 2x2 montage:
#
#                 consistent ANS            inconsistent ANS
#   happiness     P = 100, S = 0            P = 0, S = 100
#   fear          P = 0, S = 100            P = 100, S = 0
#
# Usage: scripts/figure6.sh [build-dir]   (default: build/, built with scripts/build.sh
# when vagus-render is missing there)
# Environment: FIGURE6_SIZE (edge of each still in pixels, default 640), FIGURE6_TIME (the
# still's time in seconds, default 30), FIGURE6_SEED (default 1), FIGURE6_CHARACTER
# (vagus-render --character, default ICT-FaceKit when found), FIGURE6_ZOOM and FIGURE6_TARGET
# (vagus-render --zoom and --target: default 1.15 times closer, aimed at 0,0.012,0.055 m,
# between the eyes and the nose, so the face from chin to upper forehead fills each still
# and the forehead's sweat is in view), FIGURE6_OUT (default
# docs/images), FIGURE6_NO_BUILD=1 (fail instead of building when vagus-render is missing).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fig=figure6.sh fig_env=FIGURE6
source "$root/scripts/figure-common.sh"
build="${1:-$root/build}"
size="${FIGURE6_SIZE:-640}"
time="${FIGURE6_TIME:-30}"
seed="${FIGURE6_SEED:-1}"
zoom="${FIGURE6_ZOOM:-1.15}"
target="${FIGURE6_TARGET:-0,0.012,0.055}"
outdir="${FIGURE6_OUT:-$root/docs/images}"
render="$build/tools/vagus_render/vagus-render"

figure_tools "$build" "$render"
figure_need ffmpeg "for the montage"

# Row-major: happiness consistent, happiness inconsistent, fear consistent, fear inconsistent.
conditions=(happiness_consistent happiness_inconsistent fear_consistent fear_inconsistent)
figure_character_args

mkdir -p "$outdir/figure6"
outdir="$(cd "$outdir" && pwd)"
cd "$root"  # sidecars name the BML file relative to the repository
for c in "${conditions[@]}"; do
  "$render" "examples/figure6/$c.bml" "${character_args[@]}" \
    --still "$time" --size "${size}x${size}" --seed "$seed" --view front \
    --zoom "$zoom" --target "$target" \
    -o "$outdir/figure6/$c.png" -q
  echo "figure6.sh: $outdir/figure6/$c.png"
done

# 2x2 montage.
tiles=()
for c in "${conditions[@]}"; do tiles+=("$outdir/figure6/$c.png"); done
figure_montage "$outdir/figure6.png" "[0][1]hstack=inputs=2[top];[2][3]hstack=inputs=2[bottom];[top][bottom]vstack=inputs=2" "${tiles[@]}"

# The montage's own sidecar: which still is where, and how they were made.
figure_write "$outdir/figure6.json" <<EOF
{
  "format": "vagus-figure",
  "figure": "Tisserand et al. (IVA 2020), Figure 6",
  "image": {"file": "figure6.png", "width": $((2 * size)), "height": $((2 * size))},
  "layout": {
    "rows": ["happiness", "fear"],
    "columns": ["consistent", "inconsistent"],
    "tiles": [
      {"row": 0, "column": 0, "still": "figure6/happiness_consistent.png", "sympathetic": 0, "parasympathetic": 100},
      {"row": 0, "column": 1, "still": "figure6/happiness_inconsistent.png", "sympathetic": 100, "parasympathetic": 0},
      {"row": 1, "column": 0, "still": "figure6/fear_consistent.png", "sympathetic": 100, "parasympathetic": 0},
      {"row": 1, "column": 1, "still": "figure6/fear_inconsistent.png", "sympathetic": 0, "parasympathetic": 100}
    ]
  },
  "time": $time,
  "seed": $seed,
  "camera": {"view": "front", "zoom": $zoom, "target": [$target]},
  "source": "examples/figure6/",
  "sidecars": "figure6/<condition>.json"
}
EOF
echo "figure6.sh: $outdir/figure6.png"
