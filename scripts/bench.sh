#!/usr/bin/env bash
# Whole-trip benchmark: runs the TDEAS case-study trip RUNS times (default 3) and
# prints the median wall time and the simulated vehicle-steps per second.
# Then the per-run model build cost of a sweep against the run (bench/build_cost).
# Never part of the test suite. Usage: scripts/bench.sh [RUNS] [extra haulsim run args]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
shift || true
[ -x build/haulsim ] || scripts/setup.sh
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
times=()
for i in $(seq 1 "$runs"); do
  t0=$(date +%s%N)
  build/haulsim run studies/tdeas_case/trip.toml -o "$out/trip.h5" -q "$@"
  t1=$(date +%s%N)
  ms=$(( (t1 - t0) / 1000000 ))
  times+=("$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))")
  echo "run $i: ${times[-1]} s" >&2
done
/usr/bin/python3 - "$out/trip.h5" "${times[@]}" <<'PY'
import sys, statistics, h5py
f = h5py.File(sys.argv[1], "r")
walls = [float(t) for t in sys.argv[2:]]
steps = int(f["summary/steps"][()])
n = f["train/mass"].shape[0]
med = statistics.median(walls)
print(f"whole trip: {f['summary/trip_time'][()]:.0f} s simulated, {steps} steps x {n} vehicles")
print(f"wall time: median {med:.2f} s over {len(walls)} runs (min {min(walls):.2f}, max {max(walls):.2f})")
print(f"vehicle-steps per second: {steps * n / med:.3e}")
print(f"faster than real time by: {f['summary/trip_time'][()] / med:.0f}x")
PY
echo
echo "per-run model build cost of a sweep (bench/build_cost, two-wagon impacts):"
build/bench/build_cost
