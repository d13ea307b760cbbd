#!/usr/bin/env bash
# Benchmarks (never part of the test suite). Prints, measured side by side in one
# invocation on this machine:
#  1. the speed and accuracy table (scripts/bench_table.py): the case-study trip
#     segment with the default solver and the fixed-step RK4 baseline at 1 ms, each
#     against a converged reference; the whole trip; sweep throughput on 1 and 2
#     threads; peak memory of 1,000- and 10,000-run scalar sweeps;
#  2. the per-run model build cost of a sweep against the run (bench/build_cost);
#  3. the Google Benchmark micro-benchmarks (bench/micro_bench), when built.
# Usage: scripts/bench.sh [RUNS] [SEGMENT_S]   (defaults: 3 runs per median, 600 s)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
segment=${2:-600}
[ -x build/haulsim ] || scripts/setup.sh
cmake --build build -j "$(nproc)" > /dev/null
/usr/bin/python3 scripts/bench_table.py build --runs "$runs" --segment "$segment"
echo
echo "per-run model build cost of a sweep (bench/build_cost, two-wagon impacts):"
build/bench/build_cost
if [ -x build/bench/micro_bench ]; then
  echo
  echo "micro-benchmarks (bench/micro_bench, medians of 5 repetitions):"
  build/bench/micro_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null |
    grep -E "_median|^Benchmark|^-" || true
fi
