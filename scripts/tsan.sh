#!/usr/bin/env bash
# Builds the daemon, HTTP, speech-wiring, security and face-output tests with ThreadSanitizer
# in build-tsan and runs them: vagusd's I/O, clock, speech-synthesis, file-writing and
# face-output threads under a data-race detector. Only what those tests need is built (no GL
# tests, no benchmarks).
#   bash scripts/tsan.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${VAGUS_TSAN_DIR:-$root/build-tsan}"
jobs="${VAGUS_JOBS:-$(nproc)}"
bash "$root/scripts/setup.sh"
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
if [ ! -f "$dir/build.ninja" ]; then
  cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
    -DVAGUS_TSAN=ON -DVAGUS_BUILD_BENCH=OFF -DVAGUS_BUILD_GL_TESTS=OFF >/dev/null
fi
cmake --build "$dir" -j "$jobs" --target test_server test_http test_security test_speech_wiring test_outputs \
  vagusd vagus-send vagus-render
# halt_on_error: the first race fails its test; second_deadlock_stack: both stacks of a
# lock-order report.
(cd "$dir" && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
   ctest --output-on-failure --timeout 900 -j 2 -L '^(server|http|security|speech_wiring|outputs)$')
