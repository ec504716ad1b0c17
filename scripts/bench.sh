#!/usr/bin/env bash
# Runs every benchmark the build lists (build/benches.txt), printing their figures.
set -euo pipefail
build=${1:-build}
while read -r b; do
  [ -n "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
done < "$build/benches.txt"
