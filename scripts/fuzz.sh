#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang-14 (ASan + UBSan) in build-fuzz and runs
# each for a bounded time; fails on any crash, leak, timeout or out-of-memory.
#   scripts/fuzz.sh [SECONDS] [TARGET...]      (default: VAGUS_FUZZ_SECONDS, else 30; all targets)
#   VAGUS_FUZZ_SECONDS=600 bash scripts/fuzz.sh   # a longer soak
# Seeds come from tests/fuzz/corpus/TARGET (hostile inputs found before are kept there, so
# every run replays them); new inputs go to build-fuzz/corpus/TARGET, findings to
# build-fuzz/artifacts/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${VAGUS_FUZZ_DIR:-$root/build-fuzz}"
seconds="${VAGUS_FUZZ_SECONDS:-30}"
if [ $# -gt 0 ] && [[ "$1" =~ ^[0-9]+$ ]]; then seconds="$1"; shift; fi
jobs="${VAGUS_JOBS:-$(nproc)}"
# Per input: a slow one is a finding (-timeout), and so is memory past what the limits of the
# loaders allow (-rss_limit_mb, -malloc_limit_mb).
rss_mb="${VAGUS_FUZZ_RSS_MB:-2048}"
# A smoke run that gates a commit must not depend on luck: VAGUS_FUZZ_SEED fixes libFuzzer's
# random seed and VAGUS_FUZZ_RUNS bounds the inputs tried, so the same tree tries the same
# inputs on every machine (SECONDS still caps the time). Unset, each run explores afresh.
seed="${VAGUS_FUZZ_SEED:-0}"
runs="${VAGUS_FUZZ_RUNS:--1}"
timeout_s="${VAGUS_FUZZ_TIMEOUT:-10}"

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"  # as build.sh
fi
if [ ! -f "$dir/build.ninja" ]; then
  # -Werror stays for gcc trees; clang words some warnings differently.
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "${launcher[@]}" -DVAGUS_FUZZ=ON -DVAGUS_WERROR=OFF -DVAGUS_BUILD_BENCH=OFF \
    -DVAGUS_BUILD_GL_TESTS=OFF >/dev/null
fi
cmake --build "$dir" -j "$jobs" --target vagus_fuzz

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  # VAGUS_FUZZ_SKIP: targets left out of this run (space-separated), e.g. one whose known
  # finding is not fixed yet.
  for src in "$root"/tests/fuzz/*_fuzz.cpp; do
    t="$(basename "$src" .cpp)"
    [[ " ${VAGUS_FUZZ_SKIP:-} " == *" $t "* ]] && { echo "fuzz: $t skipped (VAGUS_FUZZ_SKIP)"; continue; }
    targets+=("$t")
  done
fi
mkdir -p "$dir/artifacts"
failed=()
for t in "${targets[@]}"; do
  seeds="$root/tests/fuzz/corpus/$t"
  work="$dir/corpus/$t"
  mkdir -p "$work"
  args=(-max_total_time="$seconds" -seed="$seed" -runs="$runs" -rss_limit_mb="$rss_mb" -malloc_limit_mb="$rss_mb"
        -timeout="$timeout_s" -print_final_stats=1 -artifact_prefix="$dir/artifacts/$t-")
  [ -f "$root/tests/fuzz/$t.dict" ] && args+=(-dict="$root/tests/fuzz/$t.dict")
  dirs=("$work")
  [ -d "$seeds" ] && dirs+=("$seeds")
  echo "fuzz: $t for ${seconds}s"
  if ! ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
       "$dir/tests/fuzz/$t" "${args[@]}" "${dirs[@]}" >"$dir/artifacts/$t.log" 2>&1; then
    tail -n 60 "$dir/artifacts/$t.log"
    failed+=("$t")
  else
    grep -E '^stat::number_of_executed_units|^Done' "$dir/artifacts/$t.log" | tr '\n' ' ' || true
    echo
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $dir/artifacts/, logs in $dir/artifacts/*.log)" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds}s each, nothing found"
