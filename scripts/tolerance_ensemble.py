#!/usr/bin/python3
"""What the solver's tolerances buy on the case-study trip, over an ensemble of models.

One run's worst envelope and peak buff are single draws of poorly conditioned
quantities (docs/integration.md, "Draws"). This script runs the first SEGMENT_S
seconds of studies/tdeas_case/trip.toml, with the recorded controls of the default
run replayed, as DRAWS draws: the C80 wagons 1e-5 k heavier, k = 0 to DRAWS - 1. Each
draw has a reference (rosenbrock2 at 0.01 kN and 1e-6 m/s, cached in
BUILD_DIR/bench_cache and shared with scripts/bench.sh), and every setting asked for
runs on every draw. It prints the median steps, then the medians of the draws
against the references' medians: peak draft, peak buff, worst connection envelope,
the rms of all envelopes, the worst energy term (the measures of
scripts/bench_table.py) and the draft-gear dissipation's own error (the energy
measure reads a term that small against a thousandth of the largest one). Then what
one draw is off against the references' medians (the median over the draws), for
the peak buff and the worst envelope, and the same for the references' own draws:
the floor that the trip's sensitivity sets. The last column is the worst envelope of
the draws' mean trip against the references' mean trip: steadier than the median's
where a connection's envelope falls in two modes from draw to draw (bench_table.Mean).
A last line gives what the ensemble resolves: the references' even draws against
their odd draws, for the median and the mean trips.

Usage: tolerance_ensemble.py BUILD_DIR [--segment S] [--draws K]
                             [--settings F:R,F:R,...]   (force kN : tolerance_mps)
                             [--set PATH=VALUE ...]     (every run, the references too)
                             [--scheme NAME]            (the draws' solver.scheme; the
                                                         references stay rosenbrock2)
                             [--keep DIR]               (keep the draws' trip files there)
"""
import hashlib
import argparse
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_table import (REFERENCE_TOLERANCES, TRIP, Trip, draw_mass, ensemble_errors, halves_resolution,  # noqa: E402
                         prune_cache, reference_path, replayed_segment)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build")
    ap.add_argument("--segment", type=float, default=600.0, help="simulated seconds (default 600)")
    ap.add_argument("--draws", type=int, default=12, help="draws in the ensemble (default 12)")
    ap.add_argument("--settings", default="8:8e-4,4:4e-4,2:2e-4,1:1e-4",
                    help="comma-separated force_tolerance_kN:tolerance_mps pairs (default %(default)s; "
                         "the solver's defaults are 1:1e-4)")
    ap.add_argument("--keep", metavar="DIR",
                    help="keep every draw's trip file in DIR (a new directory), as m_F_R_K.h5")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="a scenario value for every run, the references too, as for haulsim run (repeatable)")
    ap.add_argument("--scheme", choices=("rosenbrock2", "rosenbrock2_midpoint"),
                    help="the draws' solver.scheme (default: the scenario's); the references are the same either way")
    a = ap.parse_args()
    try:
        settings = [(float(f), float(r)) for f, r in (p.split(":") for p in a.settings.split(","))]
    except ValueError:
        sys.exit(f"tolerance_ensemble: --settings {a.settings!r}: expected pairs such as 1:1e-4,0.5:5e-5")
    if a.draws < 2 or any(f <= 0 or r <= 0 for f, r in settings):
        sys.exit("tolerance_ensemble: --draws must be at least 2 and every tolerance positive")
    hs = os.path.join(a.build, "haulsim")
    if not os.path.isfile(hs):
        sys.exit(f"tolerance_ensemble: {hs}: no such file (build first: scripts/setup.sh, or cmake --build build)")
    if a.keep:
        if os.path.exists(a.keep):
            sys.exit(f"tolerance_ensemble: --keep {a.keep}: already exists (allowed: a new directory)")
        os.makedirs(a.keep)
    cache = os.path.join(a.build, "bench_cache")
    os.makedirs(cache, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="haulsim_tolerance.")
    extra = [x for v in a.set for x in ("--set", v)]
    scheme = ["--set", f'solver.scheme="{a.scheme}"'] if a.scheme else []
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
            subprocess.run([hs, "run", TRIP, "-o", path, "-q"] + replay + extra + tight + draw_mass(k), check=True,
                           stdout=subprocess.DEVNULL)
        return Trip(path)

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        print(f"tolerance_ensemble: the references of {a.draws} draws (cached)...", file=sys.stderr)
        refs = list(pool.map(reference, range(a.draws)))

        def member(job):
            (f, r), k = job
            out = os.path.join(tmp, f"m_{f:g}_{r:g}_{k}.h5")
            subprocess.run([hs, "run", TRIP, "-o", out, "-q"] + replay + extra + draw_mass(k) + scheme +
                           ["--set", f"solver.force_tolerance_kN={f!r}", "--set", f"solver.tolerance_mps={r!r}"],
                           check=True, stdout=subprocess.DEVNULL)
            t = Trip(out)
            if a.keep:
                shutil.move(out, os.path.join(a.keep, os.path.basename(out)))
            else:
                os.remove(out)
            return t

        floor = ensemble_errors(refs, refs)
        print(f"\ncase-study trip, first {a.segment:g} s, recorded controls replayed; {a.draws} draws (C80 wagons "
              f"1e-5 k heavier), each with its own reference; the medians of the draws against the references' "
              f"medians, then one draw against them (the median over the draws)"
              + (f"; with {' '.join(a.set)}" if a.set else "")
              + (f"; the draws with solver.scheme = {a.scheme}" if a.scheme else "") + "\n")
        hdr = (f"{'force kN':>9s} {'tol m/s':>8s} {'steps':>9s} {'peak draft':>11s} {'peak buff':>10s} "
               f"{'worst env.':>11s} {'rms env.':>9s} {'energy':>8s} {'gear diss.':>11s} | "
               f"{'one: buff':>10s} {'one: env.':>10s} | {'mean: env.':>10s}")
        print(hdr)
        print("-" * len(hdr))
        for s in settings:
            draws = list(pool.map(member, [(s, k) for k in range(a.draws)]))
            e = ensemble_errors(draws, refs)
            print(f"{s[0]:9g} {s[1]:8g} {np.median([t.steps for t in draws]):9.0f} {100 * e[0]:9.3f} % "
                  f"{100 * e[1]:8.2f} % {100 * e[2]:9.2f} % {100 * e[3]:7.2f} % {100 * e[4]:6.3f} % "
                  f"{100 * e[5]:9.3f} % | {100 * e[6]:8.2f} % {100 * e[7]:8.2f} % | {100 * e[8]:8.2f} %", flush=True)
        label = "floor: the references' own draws"
        print(f"{label:<{hdr.index('|')}s}| {100 * floor[6]:8.2f} % {100 * floor[7]:8.2f} %")
        if a.draws >= 4:
            half_median, half_mean = halves_resolution(refs)
            print(f"resolution: the median trips of the references' even and odd draws differ by "
                  f"{100 * half_median:.2f} % at their worst envelope, their mean trips by {100 * half_mean:.2f} %")


if __name__ == "__main__":
    main()
