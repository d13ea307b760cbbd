#!/usr/bin/python3
"""What the solver's tolerances buy on the case-study trip, over an ensemble of models.

One run's worst envelope and peak buff errors are single draws of poorly conditioned
quantities (docs/integration.md). This script runs the first SEGMENT_S seconds of
studies/tdeas_case/trip.toml, with the recorded controls of the default run replayed,
on MODELS models: the C80 wagons 1e-7 k heavier, k = 0 to MODELS - 1. Each runs
against its own reference (rosenbrock2 at 0.01 kN and 1e-6 m/s, cached in
BUILD_DIR/bench_cache and shared with scripts/bench.sh), at every setting asked for.
It prints the median steps and, over the models, the median and the largest errors:
peak draft, peak buff, worst connection envelope, the rms of all envelopes, the
worst energy term (the measures of scripts/bench_table.py), and the draft-gear
dissipation's own error (the energy measure reads a term that small against a
thousandth of the largest one).

Usage: tolerance_ensemble.py BUILD_DIR [--segment S] [--models K]
                             [--settings F:R,F:R,...]   (force kN : tolerance_mps)
                             [--set PATH=VALUE ...]     (every run, the references too)
"""
import hashlib
import argparse
import concurrent.futures
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_table import (REFERENCE_TOLERANCES, TRIP, Trip, model_mass, prune_cache,  # noqa: E402
                         reference_path, replayed_segment)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build")
    ap.add_argument("--segment", type=float, default=600.0, help="simulated seconds (default 600)")
    ap.add_argument("--models", type=int, default=7, help="models in the ensemble (default 7)")
    ap.add_argument("--settings", default="2:4e-4,1:2e-4,1:1e-4,1:5e-5,0.5:5e-5",
                    help="comma-separated force_tolerance_kN:tolerance_mps pairs")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="a scenario value for every run, the references too, as for haulsim run (repeatable)")
    a = ap.parse_args()
    try:
        settings = [(float(f), float(r)) for f, r in (p.split(":") for p in a.settings.split(","))]
    except ValueError:
        sys.exit(f"tolerance_ensemble: --settings {a.settings!r}: expected pairs such as 1:1e-4,0.5:5e-5")
    if a.models < 1 or any(f <= 0 or r <= 0 for f, r in settings):
        sys.exit("tolerance_ensemble: --models must be at least 1 and every tolerance positive")
    hs = os.path.join(a.build, "haulsim")
    cache = os.path.join(a.build, "bench_cache")
    os.makedirs(cache, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="haulsim_tolerance.")
    extra = [x for v in a.set for x in ("--set", v)]
    replay = replayed_segment(hs, tmp, a.segment, extra)
    tight = REFERENCE_TOLERANCES
    stamp = int(os.path.getmtime(hs))
    freed = prune_cache(cache, stamp)
    if freed:
        print(f"tolerance_ensemble: removed {freed / 2**20:.0f} MiB of earlier binaries' references from {cache}",
              file=sys.stderr)
    if extra:  # references of their own, cached apart from scripts/bench.sh's
        stamp = f"{stamp}_{hashlib.sha1(' '.join(a.set).encode()).hexdigest()[:10]}"

    def reference(k):  # shared with scripts/bench.sh
        path = reference_path(cache, a.segment, stamp, k)
        if not os.path.exists(path):  # haulsim writes it whole or not at all
            subprocess.run([hs, "run", TRIP, "-o", path, "-q"] + replay + extra + tight + model_mass(k), check=True,
                           stdout=subprocess.DEVNULL)
        return Trip(path)

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        print(f"tolerance_ensemble: the references of {a.models} models (cached)...", file=sys.stderr)
        refs = list(pool.map(reference, range(a.models)))

        def member(job):
            (f, r), k = job
            out = os.path.join(tmp, f"m_{f:g}_{r:g}_{k}.h5")
            subprocess.run([hs, "run", TRIP, "-o", out, "-q"] + replay + extra + model_mass(k) +
                           ["--set", f"solver.force_tolerance_kN={f!r}", "--set", f"solver.tolerance_mps={r!r}"],
                           check=True, stdout=subprocess.DEVNULL)
            t = Trip(out)
            d, b, env, en = t.errors(refs[k])
            os.remove(out)
            return t.steps, d, b, env, t.rms_envelope_error(refs[k]), en, t.dissipation_error(refs[k])

        print(f"\ncase-study trip, first {a.segment:g} s, recorded controls replayed; {a.models} models (C80 wagons "
              f"1e-7 k heavier), each against its own reference; medians over the models, the largest in brackets"
              + (f"; with {' '.join(a.set)}" if a.set else "") + "\n")
        hdr = (f"{'force kN':>9s} {'tol m/s':>8s} {'steps':>9s} {'peak draft':>18s} {'peak buff':>18s} "
               f"{'worst envelope':>18s} {'rms envelopes':>14s} {'energy':>9s} {'gear dissipation':>17s}")
        print(hdr)
        print("-" * len(hdr))
        for s in settings:
            e = np.array(list(pool.map(member, [(s, k) for k in range(a.models)])))
            med, top = np.median(e, axis=0), np.max(e, axis=0)
            cell = [f"{100 * med[c]:.3f} ({100 * top[c]:.2f}) %" for c in (1, 2, 3)]
            print(f"{s[0]:9g} {s[1]:8g} {med[0]:9.0f} {cell[0]:>18s} {cell[1]:>18s} {cell[2]:>18s} "
                  f"{100 * med[4]:12.3f} % {100 * med[5]:7.3f} % {100 * med[6]:15.3f} %", flush=True)


if __name__ == "__main__":
    main()
