#!/usr/bin/env bash
# Reproduces Figure 1 of Tisserand et al. (IVA 2020): tear rendering.
#
# Plays examples/figure1/tears.bml (a sad face crying from 1 s on, one tear per second from
# each eye) with vagus-render and takes four stills of it at 1, 4, 8 and 16 s (same character,
# seed, camera and size: a close-up of the character's right eye, cheek and the side of the
# nose), writes each still and its sidecar into docs/images/figure1/, and assembles them into
# docs/images/figure1.png, a 2x2 montage in time order:
#
#   t = 1 s: dry, before the first tear     t = 4 s: the tear line, the first tears
#   t = 8 s: tears running down the cheek    t = 16 s: more tears and their wet trails
#
# Usage: scripts/figure1.sh [build-dir]   (default: build/, built with scripts/build.sh
# when vagus-render is missing there)
# Environment: FIGURE1_SIZE (edge of each still in pixels, default 640), FIGURE1_TIMES (the
# stills' times in seconds, four of them, default "1 4 8 16"), FIGURE1_SEED (default 1),
# FIGURE1_CHARACTER (vagus-render --character, default ICT-FaceKit when found), FIGURE1_ZOOM
# and FIGURE1_TARGET (vagus-render --zoom and --target: default 2.8 times closer, aimed at
# -0.02,0.012,0.09 m, below the character's right eye beside the nose, so the eye, the inner
# corner the tears well up from and the cheek they run down fill each still), FIGURE1_OUT
# (default docs/images), FIGURE1_NO_BUILD=1 (fail instead of building when vagus-render is
# missing).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fig=figure1.sh fig_env=FIGURE1
source "$root/scripts/figure-common.sh"
build="${1:-$root/build}"
size="${FIGURE1_SIZE:-640}"
read -r -a times <<<"${FIGURE1_TIMES:-1 4 8 16}"
seed="${FIGURE1_SEED:-1}"
zoom="${FIGURE1_ZOOM:-2.8}"
target="${FIGURE1_TARGET:--0.02,0.012,0.09}"
outdir="${FIGURE1_OUT:-$root/docs/images}"
render="$build/tools/vagus_render/vagus-render"

if [ "${#times[@]}" -ne 4 ]; then
  echo "figure1.sh: FIGURE1_TIMES wants four times, not '${FIGURE1_TIMES:-}'" >&2
  exit 2
fi
figure_tools "$build" "$render"
figure_need ffmpeg "for the montage"

figure_character_args

mkdir -p "$outdir/figure1"
outdir="$(cd "$outdir" && pwd)"
cd "$root"  # sidecars name the BML file relative to the repository
stills=()
for t in "${times[@]}"; do
  still="tears_t${t}s"
  "$render" examples/figure1/tears.bml "${character_args[@]}" \
    --still "$t" --size "${size}x${size}" --seed "$seed" --view front \
    --zoom "$zoom" --target "$target" \
    -o "$outdir/figure1/$still.png" -q
  stills+=("$still")
  echo "figure1.sh: $outdir/figure1/$still.png"
done

# 2x2 montage.
tiles=()
for s in "${stills[@]}"; do tiles+=("$outdir/figure1/$s.png"); done
figure_montage "$outdir/figure1.png" "[0][1]hstack=inputs=2[top];[2][3]hstack=inputs=2[bottom];[top][bottom]vstack=inputs=2" "${tiles[@]}"

# The montage's own sidecar: which still is where, and how they were made.
figure_write "$outdir/figure1.json" <<JSON
{
  "format": "vagus-figure",
  "figure": "Tisserand et al. (IVA 2020), Figure 1",
  "image": {"file": "figure1.png", "width": $((2 * size)), "height": $((2 * size))},
  "layout": {
    "rows": 2,
    "columns": 2,
    "order": "time, row-major",
    "tiles": [
      {"row": 0, "column": 0, "still": "figure1/${stills[0]}.png", "time": ${times[0]}},
      {"row": 0, "column": 1, "still": "figure1/${stills[1]}.png", "time": ${times[1]}},
      {"row": 1, "column": 0, "still": "figure1/${stills[2]}.png", "time": ${times[2]}},
      {"row": 1, "column": 1, "still": "figure1/${stills[3]}.png", "time": ${times[3]}}
    ]
  },
  "tears": {"frequency": 1, "side": "BOTH", "start": 1},
  "seed": $seed,
  "camera": {"view": "front", "zoom": $zoom, "target": [$target]},
  "source": "examples/figure1/tears.bml",
  "sidecars": "figure1/<still>.json"
}
JSON
echo "figure1.sh: $outdir/figure1.png"
