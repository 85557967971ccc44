# Shared by the figure scripts (figure1.sh, figure2.sh, figure4.sh, figure6.sh,
# before-after.sh): sourced, not run. Each script sets `fig` (its name in messages) and
# `fig_env` (its environment prefix, e.g. FIGURE4) before sourcing.

# Builds the tree when one of the named tools is missing, unless ${fig_env}_NO_BUILD=1 asks to
# fail instead. Usage: figure_tools BUILD_DIR TOOL...
figure_tools() {
  local build="$1" tool missing=""
  shift
  for tool in "$@"; do
    if [ ! -x "$tool" ]; then missing="$tool"; fi
  done
  [ -z "$missing" ] && return 0
  local no_build="${fig_env}_NO_BUILD"
  if [ "${!no_build:-0}" = "1" ]; then
    echo "$fig: $missing not found" >&2
    exit 1
  fi
  bash "$root/scripts/build.sh" "$build"
}

# Fails with a message naming why COMMAND is needed. Usage: figure_need COMMAND WHY
figure_need() {
  command -v "$1" >/dev/null || { echo "$fig: $1 is needed $2" >&2; exit 1; }
}

# character_args: the --character option when ${fig_env}_CHARACTER names one, else nothing.
figure_character_args() {
  local var="${fig_env}_CHARACTER"
  character_args=()
  if [ -n "${!var:-}" ]; then character_args=(--character "${!var}"); fi
}

# Writes a montage of the input images with an ffmpeg filter graph. The file is written beside
# the target and renamed, so a reader never sees half a file.
# Usage: figure_montage OUT.png FILTER IMAGE...
figure_montage() {
  local out="$1" filter="$2" image inputs=()
  shift 2
  for image in "$@"; do inputs+=(-i "$image"); done
  ffmpeg -hide_banner -loglevel error -y "${inputs[@]}" -filter_complex "$filter" \
    -frames:v 1 -f image2 -c:v png "$out.part"
  mv "$out.part" "$out"
}

# Writes standard input to FILE the same way (beside it, then renamed). Usage: figure_write FILE
figure_write() {
  cat > "$1.part"
  mv "$1.part" "$1"
}
