#!/usr/bin/env bash
# The Vagus demo: set up, build, start vagusd with its default head (rendering on, offscreen:
# no display needed), play examples/demo.bml through vagus-send with stills at its key moments,
# print the feedback and where the pictures are, and shut the daemon down cleanly.
# Usage: scripts/demo.sh [build-dir]
#   VAGUS_DEMO_PORT=7500   pin the BML port (default: a free one)
#   VAGUS_DEMO_HTTP_PORT=7580  pin the HTTP port of the control panel (default: a free one)
#   VAGUS_DEMO_STAY=1      keep the daemon running after the demo (the panel stays up) until Ctrl-C
#   VAGUS_DEMO_OUT=DIR     where the stills go (default: out/demo in the source tree)
#   VAGUS_DEMO_SIZE=WxH    still and live frame size (default 640x480)
#   VAGUS_SKIP_BUILD=1     play against an existing build without setup and build
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
out="${VAGUS_DEMO_OUT:-$root/out/demo}"

if [ "${VAGUS_SKIP_BUILD:-0}" != "1" ]; then
  bash "$root/scripts/setup.sh"
  bash "$root/scripts/build.sh" "$build"
fi

vagusd="$build/server/vagusd"
send="$build/clients/vagus-send"
for tool in "$vagusd" "$send"; do
  if [ ! -x "$tool" ]; then
    echo "demo: $tool is missing (build first, or unset VAGUS_SKIP_BUILD)" >&2
    exit 1
  fi
done
stills=(01-start 02-smile-peak 03-nod-stroke 04-end)
mkdir -p "$out"
out="$(cd "$out" && pwd)"
for s in "${stills[@]}"; do rm -f "$out/$s.png" "$out/$s.json"; done
log="$(mktemp -d)"
daemon=""
cleanup() {
  if [ -n "$daemon" ] && kill -0 "$daemon" 2>/dev/null; then kill -TERM "$daemon" 2>/dev/null || true; fi
  rm -rf "$log"
}
trap cleanup EXIT

# Start the daemon on a free port (or VAGUS_DEMO_PORT) and read the port it announces. It
# announces it once the character is loaded (the first run imports ICT-FaceKit into the cache,
# which takes longer) and the renderer is warm.
"$vagusd" --bml-port "${VAGUS_DEMO_PORT:-0}" --http-port "${VAGUS_DEMO_HTTP_PORT:-0}" --output-dir "$out" \
  --render-size "${VAGUS_DEMO_SIZE:-640x480}" >"$log/stdout" 2>"$log/stderr" &
daemon=$!
port=""
for _ in $(seq 1 600); do
  port="$(sed -n 's/^bml-port=//p' "$log/stdout")"
  [ -n "$port" ] && break
  if ! kill -0 "$daemon" 2>/dev/null; then
    echo "vagusd did not start:" >&2
    cat "$log/stderr" >&2
    exit 1
  fi
  sleep 0.2
done
if [ -z "$port" ]; then
  echo "vagusd did not announce its port" >&2
  exit 1
fi
sed 's/^/  /' "$log/stderr"
for _ in $(seq 1 50); do
  http_port="$(sed -n 's/^http-port=//p' "$log/stdout")"
  [ -n "$http_port" ] && break
  sleep 0.1
done
echo "vagusd is listening on 127.0.0.1:$port (pid $daemon)"
echo "control panel and live stream: http://127.0.0.1:${http_port:-?}/"

# Stills: as the block starts, at the smile's peak (held on the stressed word by the
# block's constraint), at the nod's stroke, and after the block has ended.
echo "playing examples/demo.bml:"
status=0
"$send" --port "$port" --timeout 60 \
  --still-at demo:start=01-start.png \
  --still-at demo:joy:attackPeak=02-smile-peak.png \
  --still-at demo:nod:stroke=03-nod-stroke.png \
  --still 04-end.png \
  "$root/examples/demo.bml" | tee "$log/feedback" || status=$?

if [ "${VAGUS_DEMO_STAY:-0}" = "1" ]; then
  echo "the daemon stays up: open http://127.0.0.1:${http_port:-?}/ ; Ctrl-C to stop"
  wait "$daemon" || true
fi
# Clean shutdown: SIGTERM ends every block with feedback and exits 0.
kill -TERM "$daemon"
daemon_status=0
wait "$daemon" || daemon_status=$?
daemon=""
echo "vagusd stopped (exit status $daemon_status); vagus-send exit status $status"

echo
echo "=== where to look ==="
found=0
for s in "${stills[@]}"; do
  png="$out/$s.png"
  [ -e "$png" ] || continue
  found=$((found + 1))
  echo "  $png"
  echo "      parameters: ${png%.png}.json"
done
if [ "$found" -eq 0 ]; then
  echo "  no stills were written; the daemon said:" >&2
  sed 's/^/  /' "$log/stderr" >&2
  exit 1
fi
echo "  (every PNG has a JSON sidecar beside it: Action Units, autonomic tones, effectors,"
echo "   camera, light and renderer that made the frame)"
[ "$status" -eq 0 ] && [ "$daemon_status" -eq 0 ] && [ "$found" -eq 4 ]
