#!/usr/bin/env bash
# Fills the user asset cache with ICT-FaceKit Light (MIT) from its public git repository:
#   ${XDG_CACHE_HOME:-~/.cache}/vagus/assets/ict-facekit/FaceXModel
# Vagus finds it there through its asset search path (VAGUS_ASSETS, ../shared/assets, then
# this cache). Needs git and network access; fails with a clear message when offline.
#
#   scripts/fetch-assets.sh            fetch unless already present
#   scripts/fetch-assets.sh --force    fetch again
set -euo pipefail

REPO_URL="${VAGUS_ICT_FACEKIT_URL:-https://github.com/ICT-VGL/ICT-FaceKit}"
CACHE_ROOT="${XDG_CACHE_HOME:-${HOME:?HOME is not set}/.cache}/vagus/assets"
DEST="$CACHE_ROOT/ict-facekit"
FORCE=0
for arg in "$@"; do
  case "$arg" in
    --force) FORCE=1 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "fetch-assets: unknown argument '$arg'" >&2; exit 2 ;;
  esac
done

if [[ $FORCE -eq 0 && -f "$DEST/FaceXModel/generic_neutral_mesh.obj" ]]; then
  echo "fetch-assets: ICT-FaceKit already in $DEST (use --force to fetch again)"
  exit 0
fi
if ! command -v git >/dev/null 2>&1; then
  echo "fetch-assets: git is not installed" >&2
  exit 1
fi

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
echo "fetch-assets: cloning $REPO_URL (depth 1)"
if ! GIT_TERMINAL_PROMPT=0 timeout 600 git clone --quiet --depth 1 "$REPO_URL" "$TMP/ict" 2>"$TMP/git.log"; then
  echo "fetch-assets: cannot clone $REPO_URL (offline, or the repository moved):" >&2
  sed 's/^/  /' "$TMP/git.log" >&2
  echo "fetch-assets: Vagus still runs, with its built-in head." >&2
  exit 1
fi
if [[ ! -f "$TMP/ict/FaceXModel/generic_neutral_mesh.obj" ]]; then
  echo "fetch-assets: the clone has no FaceXModel/generic_neutral_mesh.obj" >&2
  exit 1
fi
# Some checkouts keep the large OBJ files in Git LFS: a pointer file is not a mesh.
if head -c 200 "$TMP/ict/FaceXModel/generic_neutral_mesh.obj" | grep -q 'git-lfs'; then
  echo "fetch-assets: the OBJ files are Git LFS pointers; install git-lfs and run again" >&2
  exit 1
fi

mkdir -p "$DEST"
rm -rf "$DEST/FaceXModel.partial"
cp -r "$TMP/ict/FaceXModel" "$DEST/FaceXModel.partial"
for f in LICENSE README.md; do
  [[ -f "$TMP/ict/$f" ]] && cp "$TMP/ict/$f" "$DEST/$f"
done
git -C "$TMP/ict" rev-parse HEAD > "$DEST/SOURCE_COMMIT"
rm -rf "$DEST/FaceXModel"
mv "$DEST/FaceXModel.partial" "$DEST/FaceXModel"
echo "fetch-assets: ICT-FaceKit $(cat "$DEST/SOURCE_COMMIT") in $DEST/FaceXModel" \
     "($(ls "$DEST/FaceXModel" | wc -l) files)"
