#!/usr/bin/env bash
# Builds and runs every benchmark in bench/ and prints its figures (bench/README.md keeps them).
# Usage: scripts/bench.sh [build-dir] [benchmark filter regex]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
filter="${2:-.}"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" "$build"
uptime
for exe in "$build"/bench/bench_*; do
  [ -x "$exe" ] || continue
  echo "== $(basename "$exe")"
  "$exe" --benchmark_filter="$filter" --benchmark_repetitions=3 \
         --benchmark_report_aggregates_only=true
done
