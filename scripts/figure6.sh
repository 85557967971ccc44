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
build="${1:-$root/build}"
size="${FIGURE6_SIZE:-640}"
time="${FIGURE6_TIME:-30}"
seed="${FIGURE6_SEED:-1}"
zoom="${FIGURE6_ZOOM:-1.15}"
target="${FIGURE6_TARGET:-0,0.012,0.055}"
outdir="${FIGURE6_OUT:-$root/docs/images}"
render="$build/tools/vagus_render/vagus-render"

if [ ! -x "$render" ]; then
  if [ "${FIGURE6_NO_BUILD:-0}" = "1" ]; then
    echo "figure6.sh: $render not found" >&2
    exit 1
  fi
  bash "$root/scripts/build.sh" "$build"
fi
command -v ffmpeg >/dev/null || { echo "figure6.sh: ffmpeg is needed for the montage" >&2; exit 1; }

# Row-major: happiness consistent, happiness inconsistent, fear consistent, fear inconsistent.
conditions=(happiness_consistent happiness_inconsistent fear_consistent fear_inconsistent)
character_args=()
if [ -n "${FIGURE6_CHARACTER:-}" ]; then character_args=(--character "$FIGURE6_CHARACTER"); fi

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

# 2x2 montage; written beside the target and renamed so a reader never sees half a file.
tiles=()
for c in "${conditions[@]}"; do tiles+=(-i "$outdir/figure6/$c.png"); done
ffmpeg -hide_banner -loglevel error -y "${tiles[@]}" \
  -filter_complex "[0][1]hstack=inputs=2[top];[2][3]hstack=inputs=2[bottom];[top][bottom]vstack=inputs=2" \
  -frames:v 1 -f image2 -c:v png "$outdir/figure6.png.part"
mv "$outdir/figure6.png.part" "$outdir/figure6.png"

# The montage's own sidecar: which still is where, and how they were made.
cat > "$outdir/figure6.json.part" <<EOF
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
mv "$outdir/figure6.json.part" "$outdir/figure6.json"
echo "figure6.sh: $outdir/figure6.png"
