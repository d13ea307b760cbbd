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

With --model-set PATH=VALUE (repeatable) it also measures what a change of the model
does, converged: every draw gets a second reference with the change, replaying the
same controls (recorded without it), and the median trip of those references is
compared with the median trip of the first ones: the signed differences of the peaks
and of the draft-gear dissipation, the rms and the worst of the envelope
differences, the mean signed difference of the buff envelopes, and the worst other
energy term. Beside each, what the ensemble resolves: the even draws' median trip
against the odd draws', of the references as set and of those with the change
(4 draws at least). --settings none skips the draws and prints only that.

Usage: tolerance_ensemble.py BUILD_DIR [--segment S] [--draws K]
                             [--settings F:R,F:R,...]   (force kN : tolerance_mps)
                             [--set PATH=VALUE ...]     (every run, the references too)
                             [--scheme NAME]            (the draws' solver.scheme; the
                                                         references stay rosenbrock2)
                             [--keep DIR]               (keep the draws' trip files there)
                             [--model-set PATH=VALUE ...] (a change of the model, measured
                                                         converged against the scenario as set)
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
from bench_table import (REFERENCE_TOLERANCES, TRIP, Median, Trip, draw_mass, ensemble_errors,  # noqa: E402
                         halves_resolution, prune_cache, reference_path, replayed_segment)


def model_difference(refs, changed, a):
    """Prints the median trip of the references CHANGED (the model changed) against the
    median trip of REFS (the scenario as set), and beside each figure the even draws'
    median trip against the odd draws', of REFS and of CHANGED: the resolution."""
    def figures(x, y):
        """Signed peak draft, peak buff and dissipation of median trip x against y
        (relative), the rms and worst envelope differences, the mean signed buff
        envelope difference, and the worst other energy term."""
        mx, my = Median(x), Median(y)
        rel = lambda u, v: (u - v) / max(abs(v), 1e3)  # noqa: E731
        _d, _b, env, _en = mx.errors(my)
        buff = np.abs(mx.env_min) - np.abs(my.env_min)
        buff_mean = float(np.mean(buff / np.maximum(np.abs(my.env_min), 1.0)))
        big = max(max(abs(v) for v in my.energy.values()), 1e3)
        other = max(abs(mx.energy[k] - my.energy[k]) / max(abs(my.energy[k]), 1e-3 * big)
                    for k in my.energy if k != "draft_gear")
        return (rel(mx.draft, my.draft), rel(mx.buff, my.buff), rel(mx.energy["draft_gear"], my.energy["draft_gear"]),
                mx.rms_envelope_error(my), env, buff_mean, other)

    diff = figures(changed, refs)
    res_set = figures(refs[0::2], refs[1::2])
    res_changed = figures(changed[0::2], changed[1::2])
    names = ("peak draft", "peak buff", "draft-gear dissipation", "envelopes, rms", "envelopes, worst",
             "buff envelopes, mean", "other energy, worst")
    signed = (True, True, True, False, False, True, False)
    print(f"\nmodel change: {' '.join(a.model_set)}, against the scenario as set"
          + (f" ({' '.join(a.set)})" if a.set else "")
          + f"; case-study trip, first {a.segment:g} s, the same controls; the median trips of {a.draws} references "
          f"each (rosenbrock2 at 0.01 kN and 1e-6 m/s, C80 wagons 1e-5 k heavier)\n")
    hdr = f"{'':24s} {'difference':>11s} {'resolution: as set':>19s} {'with the change':>16s}"
    print(hdr)
    print("-" * len(hdr))
    for name, sg, d, r0, r1 in zip(names, signed, diff, res_set, res_changed):
        fmt = (lambda x: f"{100 * x:+9.3f} %") if sg else (lambda x: f"{100 * x:9.3f} %")  # noqa: E731
        print(f"{name:24s} {fmt(d):>11s} {100 * abs(r0):17.3f} % {100 * abs(r1):14.3f} %")
    print("  resolution: the even draws' median trip against the odd draws' (magnitudes); a difference of that "
          "size is the trip's own sensitivity, not the change's")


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
    ap.add_argument("--model-set", action="append", default=[], metavar="PATH=VALUE",
                    help="a change of the model (repeatable): its references against the scenario's, converged, "
                         "on the same controls")
    ap.add_argument("--scheme", choices=("rosenbrock2", "rosenbrock2_midpoint"),
                    help="the draws' solver.scheme (default: the scenario's); the references are the same either way")
    a = ap.parse_args()
    try:
        settings = [] if a.settings == "none" else [(float(f), float(r))
                                                    for f, r in (p.split(":") for p in a.settings.split(","))]
    except ValueError:
        sys.exit(f"tolerance_ensemble: --settings {a.settings!r}: expected pairs such as 1:1e-4,0.5:5e-5")
    if a.draws < 2 or any(f <= 0 or r <= 0 for f, r in settings):
        sys.exit("tolerance_ensemble: --draws must be at least 2 and every tolerance positive")
    if not settings and not a.model_set:
        sys.exit("tolerance_ensemble: --settings none: allowed only with --model-set (there is nothing to run)")
    if a.model_set and a.draws < 4:
        sys.exit(f"tolerance_ensemble: --model-set with --draws {a.draws}: allowed: 4 draws or more (the "
                 "resolution compares the even draws with the odd ones)")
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
    base_stamp = stamp
    if extra:  # references of their own, cached apart from scripts/bench.sh's
        stamp = f"{stamp}_{hashlib.sha1(' '.join(a.set).encode()).hexdigest()[:10]}"
    model_extra = [x for v in a.model_set for x in ("--set", v)]
    # the changed model's references: cached apart, by the changes and the controls' --set
    model_stamp = f"{base_stamp}_{hashlib.sha1((' '.join(a.set) + ' | ' + ' '.join(a.model_set)).encode()).hexdigest()[:10]}"

    def reference(k, changed=False):  # shared with scripts/bench.sh
        path = reference_path(cache, a.segment, model_stamp if changed else stamp, k)
        if not os.path.exists(path):  # haulsim writes it whole or not at all
            subprocess.run([hs, "run", TRIP, "-o", path, "-q"] + replay + extra + (model_extra if changed else []) +
                           tight + draw_mass(k), check=True, stdout=subprocess.DEVNULL)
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

        if a.model_set:
            print(f"tolerance_ensemble: the references of {a.draws} draws with {' '.join(a.model_set)} (cached)...",
                  file=sys.stderr)
            changed = list(pool.map(lambda k: reference(k, True), range(a.draws)))
            model_difference(refs, changed, a)
        if not settings:
            return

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
