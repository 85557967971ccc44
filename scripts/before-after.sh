#!/usr/bin/env bash
# docs/images/before-after.png: the same BML, camera, seed and size rendered by two
# vagus-render binaries (an older build beside the current one), side by side, each tile
# labelled with its build and the character its sidecar names.
#
#   BEFORE_RENDER (e.g. a build of an older commit)     the current build
#   BEFORE_LABEL, character                             AFTER_LABEL, character
#
# Usage: BEFORE_RENDER=/path/to/old/vagus-render scripts/before-after.sh [build-dir]
#   (the "after" binary is build-dir/tools/vagus_render/vagus-render, default build/, built
#   with scripts/build.sh when missing)
# Environment: BEFORE_RENDER (required: the older vagus-render), BEFORE_LABEL and AFTER_LABEL
# (the labels' builds; default: `git describe --always --dirty` of the source tree each
# binary's build directory was configured from, read from its CMakeCache.txt, so a label
# says "-dirty" when that tree has uncommitted changes; give the commit a binary was built
# from when you know it), BEFORE_CHARACTER and AFTER_CHARACTER (vagus-render --character for
# each side; default: each binary's own default), BEFORE_AFTER_BML (default
# examples/figure6/fear_consistent.bml: an expression with every autonomic sign),
# BEFORE_AFTER_TIME (default 30), BEFORE_AFTER_SIZE (edge of each tile, default 640),
# BEFORE_AFTER_SEED (default 1), BEFORE_AFTER_VIEW (default front), BEFORE_AFTER_OUT (default
# docs/images), BEFORE_AFTER_NO_BUILD=1 (fail instead of building when vagus-render is
# missing). Only options every vagus-render has are passed (--still, --size, --seed, --view,
# --character), so an old binary renders the same job. Needs ffmpeg with drawtext and a font
# (fc-match sans).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fig=before-after.sh fig_env=BEFORE_AFTER
source "$root/scripts/figure-common.sh"
build="${1:-$root/build}"
before="${BEFORE_RENDER:-}"
after="$build/tools/vagus_render/vagus-render"
bml="${BEFORE_AFTER_BML:-examples/figure6/fear_consistent.bml}"
time="${BEFORE_AFTER_TIME:-30}"
size="${BEFORE_AFTER_SIZE:-640}"
seed="${BEFORE_AFTER_SEED:-1}"
view="${BEFORE_AFTER_VIEW:-front}"
outdir="${BEFORE_AFTER_OUT:-$root/docs/images}"

if [ -z "$before" ] || [ ! -x "$before" ]; then
  echo "before-after.sh: BEFORE_RENDER must name an older vagus-render binary" >&2
  exit 2
fi
figure_tools "$build" "$after"
figure_need ffmpeg "for the montage"
figure_need python3 "to read the sidecars"
font="$(fc-match -f '%{file}' sans 2>/dev/null || true)"
[ -f "$font" ] || { echo "before-after.sh: no font for the labels (fc-match sans)" >&2; exit 1; }

# The source tree a binary's build directory was configured from, described by git.
describe() {
  local dir cache src
  dir="$(cd "$(dirname "$1")" && pwd)"
  while [ "$dir" != / ] && [ ! -f "$dir/CMakeCache.txt" ]; do dir="$(dirname "$dir")"; done
  cache="$dir/CMakeCache.txt"
  src="$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$cache" 2>/dev/null || true)"
  if [ -n "$src" ] && git -C "$src" rev-parse --git-dir >/dev/null 2>&1; then
    git -C "$src" describe --always --dirty
  else
    echo "unknown build"
  fi
}
before_label="${BEFORE_LABEL:-$(describe "$before")}"
after_label="${AFTER_LABEL:-$(describe "$after")}"

mkdir -p "$outdir/before-after"
outdir="$(cd "$outdir" && pwd)"
cd "$root"  # sidecars name the BML file relative to the repository
render_side() {  # binary, character, name
  local character_args=()
  if [ -n "$2" ]; then character_args=(--character "$2"); fi
  "$1" "$bml" "${character_args[@]}" --still "$time" --size "${size}x${size}" --seed "$seed" \
    --view "$view" -o "$outdir/before-after/$3.png" -q
  echo "before-after.sh: $outdir/before-after/$3.png"
}
render_side "$before" "${BEFORE_CHARACTER:-}" before
render_side "$after" "${AFTER_CHARACTER:-}" after

character_of() {  # the character the sidecar says was drawn
  python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["character"]["name"])' "$1"
}
before_character="$(character_of "$outdir/before-after/before.json")"
after_character="$(character_of "$outdir/before-after/after.json")"

# The labels go to drawtext as files, so no character of theirs needs escaping.
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
printf 'before: %s, %s' "$before_label" "$before_character" > "$work/before.txt"
printf 'after: %s, %s' "$after_label" "$after_character" > "$work/after.txt"
strip=$((size / 16))
fontsize=$((size / 32))
label() {  # input, label file -> a filter chain that pads a strip on top and writes the label in it
  printf "[%s]pad=iw:ih+%d:0:%d:0x292b30,drawtext=fontfile='%s':textfile='%s':fontcolor=white:fontsize=%d:x=(w-text_w)/2:y=(%d-text_h)/2" \
    "$1" "$strip" "$strip" "$font" "$2" "$fontsize" "$strip"
}
figure_montage "$outdir/before-after.png" \
  "$(label 0 "$work/before.txt")[b];$(label 1 "$work/after.txt")[a];[b][a]hstack=inputs=2" \
  "$outdir/before-after/before.png" "$outdir/before-after/after.png"

json_string() { python3 -c 'import json, sys; print(json.dumps(sys.argv[1]))' "$1"; }
figure_write "$outdir/before-after.json" <<JSON
{
  "format": "vagus-figure",
  "figure": "before and after: the same job rendered by two builds",
  "image": {"file": "before-after.png", "width": $((2 * size)), "height": $((size + strip))},
  "layout": {
    "columns": ["before", "after"],
    "tiles": [
      {"column": 0, "still": "before-after/before.png", "build": $(json_string "$before_label"), "character": $(json_string "$before_character")},
      {"column": 1, "still": "before-after/after.png", "build": $(json_string "$after_label"), "character": $(json_string "$after_character")}
    ]
  },
  "time": $time,
  "seed": $seed,
  "camera": {"view": $(json_string "$view")},
  "source": $(json_string "$bml"),
  "sidecars": "before-after/before.json, before-after/after.json"
}
JSON
echo "before-after.sh: $outdir/before-after.png"
