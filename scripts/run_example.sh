#!/usr/bin/env bash
# The main job of the quick start: sets up (Debian packages + Release build), runs the
# quick-start study (64 emergency stops of the DP case-study train on a Latin
# hypercube over slack, preload, radio delay and layout) on all cores, and writes
# results/quickstart.h5, plots results/quickstart_*.png and the report
# results/quickstart_report/index.html.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p results
# exit 3: some runs failed (reported by reason); the file is complete and plots fine
build/haulsim sweep studies/quickstart/sweep.toml -o results/quickstart.h5 --overwrite || [ $? -eq 3 ]
/usr/bin/python3 scripts/plot_sweep.py results/quickstart.h5 -o results/quickstart
/usr/bin/python3 scripts/report.py results/quickstart.h5 -o results/quickstart_report/
