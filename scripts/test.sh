#!/usr/bin/env bash
# Sets up the machine, builds Vagus twice (optimised, and with ASan+UBSan) and runs every test.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" "$root/build"
(cd "$root/build" && ctest --output-on-failure --timeout 900 -j 2)
if [ "${VAGUS_SKIP_SANITIZE:-0}" != "1" ]; then
  # The sanitizer tree runs everything above the GL driver: Mesa's JIT is not instrumented and
  # crawls under ASan, so tests labelled gl* (and the GLSL lint, which needs no sanitizer)
  # stay in the optimised tree.
  labels='^(bml|scheduler|expressions|oculomotor|physiology|speech|speech_wiring|tension|character|avatar|server|render_output|http|python|media|grid|security|outputs|stomp)$'
  bash "$root/scripts/build.sh" "$root/build-asan" -DVAGUS_SANITIZE=ON -DVAGUS_BUILD_BENCH=OFF -DVAGUS_BUILD_GL_TESTS=OFF
  (cd "$root/build-asan" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
     ctest --output-on-failure --timeout 900 -j 2 -L "$labels")
fi
if [ "${VAGUS_SKIP_FUZZ:-0}" != "1" ]; then
  # A short run of every libFuzzer target (clang-14, ASan + UBSan), replaying the seed corpus
  # with its known hostile inputs; a soak is `VAGUS_FUZZ_SECONDS=600 bash scripts/fuzz.sh`.
  # The smoke is deterministic (a fixed seed and count of inputs), so that it passes or fails
  # the same way on every run of the same tree.
  VAGUS_FUZZ_SKIP="${VAGUS_FUZZ_SKIP-}" VAGUS_FUZZ_SEED="${VAGUS_FUZZ_SEED:-1}" \
    VAGUS_FUZZ_RUNS="${VAGUS_FUZZ_RUNS:-60000}" bash "$root/scripts/fuzz.sh" "${VAGUS_FUZZ_SMOKE_SECONDS:-120}"
fi
