#!/usr/bin/env bash
# The AU atlas: every Action Unit the default character's rig drives with its shapes, alone, at
# FACS intensities B, D and E (amount 0.25, 0.75, 1.0; docs/EXPRESSIONS.md), beside the neutral
# face, labelled, in one picture (default docs/images/au-atlas.png).
# Usage: scripts/au-atlas.sh [build-dir] [out.png]
#   VAGUS_ATLAS_CHARACTER=ict|builtin|FILE.glb   the character (default: the default character)
#   VAGUS_ATLAS_TILE=WxH                         one tile's size (default 160x160)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
out="${2:-$root/docs/images/au-atlas.png}"
render="$build/tools/vagus_render/vagus-render"
character_tool="$build/tools/vagus_character/vagus-character"
montage="$root/tests/perception/montage.mjs"
for tool in "$render" "$character_tool"; do
  [ -x "$tool" ] || { echo "au-atlas: $tool is missing (scripts/build.sh first)" >&2; exit 1; }
done
[ -d "$root/tests/perception/node_modules/pngjs" ] ||
  { echo "au-atlas: the montage needs pngjs: run scripts/setup.sh (npm ci in tests/perception)" >&2; exit 1; }
character="${VAGUS_ATLAS_CHARACTER:-}"
tile="${VAGUS_ATLAS_TILE:-160x160}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# The AUs whose terms are shapes (the head and eye rotations are left out: they move no shape).
mapfile -t aus < <("$character_tool" info ${character:+"$character"} 2>/dev/null |
                   sed -n 's/^  AU\([0-9]*\) .*/\1 &/p' | grep -v '\[rotation\]' | cut -d' ' -f1)
[ "${#aus[@]}" -gt 0 ] || { echo "au-atlas: the character's rig drives no shapes" >&2; exit 1; }

cat >"$work/still.bml" <<'EOF'
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="atlas"
     characterId="vagus">
  <gazeShift id="look" target="camera" influence="EYES" vg:blinkRate="0" vg:fixation="1"
             start="0" end="0.25"/>
</bml>
EOF
args=(--still 1 --size "$tile" --zoom 1.35 --target 0,0.0,0.08 -q)
[ -n "$character" ] && args+=(--character "$character")
"$render" "$work/still.bml" "${args[@]}" -o "$work/neutral.png"
tiles=()
for au in "${aus[@]}"; do
  tiles+=("$work/neutral.png=NEUTRAL")
  for grade in B:0.25 D:0.75 E:1; do
    name="${grade%%:*}" amount="${grade#*:}"
    "$render" "$work/still.bml" "${args[@]}" --au "$au=$amount" -o "$work/au$au-$name.png"
    tiles+=("$work/au$au-$name.png=AU$au $name")
  done
done
mkdir -p "$(dirname "$out")"
node "$montage" "$out" 8 "${tiles[@]}"
echo "au-atlas: ${#aus[@]} action units at B, D and E in $out"
