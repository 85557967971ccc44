#!/usr/bin/env bash
# Reproduces Figure 4 of Tisserand et al. (IVA 2020): the wrinkles system based on the
# tension map: no simulation (left), simulated wrinkles (centre), tension visualisation
# (right).
#
# Plays examples/figure4/brows_raised.bml (AU1 + AU2 at full intensity) with vagus-render and
# takes a still of it twice, with the wrinkles off (--wrinkles 0) and on (--wrinkles 1, the
# default), same character, seed, camera and size; then draws the tension map of the same
# face with `vagus-character tension`, holding the Action Units the still's sidecar lists
# (stretch red, compression blue: the TensionMap the renderer shades the wrinkles from, on a
# grey face with the same camera). Writes the three images, the stills' sidecars, into
# docs/images/figure4/ and assembles them into docs/images/figure4.png, left to right:
#
#   no wrinkles            simulated wrinkles         tension map
#   --wrinkles 0           --wrinkles 1               red stretch, blue compression
#
# Usage: scripts/figure4.sh [build-dir]   (default: build/, built with scripts/build.sh
# when vagus-render or vagus-character is missing there)
# Environment: FIGURE4_SIZE (edge of each image in pixels, default 640), FIGURE4_TIME (the
# still's time in seconds, default 2: the AUs peak at 1 s), FIGURE4_SEED (default 1),
# FIGURE4_CHARACTER (vagus-render --character, default ICT-FaceKit when found), FIGURE4_ZOOM
# and FIGURE4_TARGET (vagus-render --zoom and --target: default 1.5 times closer, aimed at
# 0,0.035,0.07 m, between the eyes, so the forehead, the brows and the eyes fill each image),
# FIGURE4_OUT (default docs/images), FIGURE4_NO_BUILD=1 (fail instead of building when a tool
# is missing). Needs ffmpeg and python3 (to read the still's sidecar).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fig=figure4.sh fig_env=FIGURE4
source "$root/scripts/figure-common.sh"
build="${1:-$root/build}"
size="${FIGURE4_SIZE:-640}"
time="${FIGURE4_TIME:-2}"
seed="${FIGURE4_SEED:-1}"
zoom="${FIGURE4_ZOOM:-1.5}"
target="${FIGURE4_TARGET:-0,0.035,0.07}"
outdir="${FIGURE4_OUT:-$root/docs/images}"
render="$build/tools/vagus_render/vagus-render"
character="$build/tools/vagus_character/vagus-character"

figure_tools "$build" "$render" "$character"
figure_need ffmpeg "for the montage"
figure_need python3 "to read the sidecar"

figure_character_args

mkdir -p "$outdir/figure4"
outdir="$(cd "$outdir" && pwd)"
cd "$root"  # sidecars name the BML file relative to the repository
for w in 0 1; do
  name=wrinkles_off
  if [ "$w" = 1 ]; then name=wrinkles_on; fi
  "$render" examples/figure4/brows_raised.bml "${character_args[@]}" \
    --still "$time" --size "${size}x${size}" --seed "$seed" --view front \
    --zoom "$zoom" --target "$target" --wrinkles "$w" \
    -o "$outdir/figure4/$name.png" -q
  echo "figure4.sh: $outdir/figure4/$name.png"
done

# The Action Units of the still, as --au options (the sidecar's actionUnits: au, side,
# intensity), so the tension map is of exactly the face the stills show.
mapfile -t au_args < <(python3 - "$outdir/figure4/wrinkles_on.json" <<'PY'
import json, sys
side = {"both": "", "left": "L", "right": "R"}
for a in json.load(open(sys.argv[1]))["actionUnits"]:
    if a["intensity"] > 0:
        print("--au")
        print(f'{a["au"]}{side[a["side"]]}={a["intensity"]:.6g}')
PY
)
tension_character=()
if [ -n "${FIGURE4_CHARACTER:-}" ]; then tension_character=("$FIGURE4_CHARACTER"); fi
"$character" tension "${tension_character[@]}" "${au_args[@]}" --size "${size}x${size}" \
  --view front --zoom "$zoom" --target "$target" -o "$outdir/figure4/tension_map.png"
echo "figure4.sh: $outdir/figure4/tension_map.png (${au_args[*]})"

# 1x3 montage.
figure_montage "$outdir/figure4.png" "[0][1][2]hstack=inputs=3" "$outdir/figure4/wrinkles_off.png" \
  "$outdir/figure4/wrinkles_on.png" "$outdir/figure4/tension_map.png"

# The montage's own sidecar: which image is where, and how they were made.
figure_write "$outdir/figure4.json" <<JSON
{
  "format": "vagus-figure",
  "figure": "Tisserand et al. (IVA 2020), Figure 4",
  "image": {"file": "figure4.png", "width": $((3 * size)), "height": $size},
  "layout": {
    "rows": ["AU1 + AU2"],
    "columns": ["no wrinkles", "simulated wrinkles", "tension map"],
    "tiles": [
      {"row": 0, "column": 0, "still": "figure4/wrinkles_off.png", "wrinkleStrength": 0},
      {"row": 0, "column": 1, "still": "figure4/wrinkles_on.png", "wrinkleStrength": 1},
      {"row": 0, "column": 2, "image": "figure4/tension_map.png", "tool": "vagus-character tension", "stretch": "red", "compression": "blue"}
    ]
  },
  "time": $time,
  "seed": $seed,
  "camera": {"view": "front", "zoom": $zoom, "target": [$target]},
  "source": "examples/figure4/brows_raised.bml",
  "sidecars": "figure4/wrinkles_off.json, figure4/wrinkles_on.json"
}
JSON
echo "figure4.sh: $outdir/figure4.png"
