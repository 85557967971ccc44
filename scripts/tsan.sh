#!/usr/bin/env bash
# Builds the daemon, HTTP and security tests with ThreadSanitizer in build-tsan and runs them:
# vagusd's I/O, clock, speech-synthesis and file-writing threads under a data-race detector.
#   bash scripts/tsan.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" "$root/build-tsan" -DVAGUS_TSAN=ON -DVAGUS_BUILD_BENCH=OFF \
  -DVAGUS_BUILD_GL_TESTS=OFF
(cd "$root/build-tsan" && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
   ctest --output-on-failure --timeout 900 -j 2 -L '^(server|http|security|speech_wiring)$')
