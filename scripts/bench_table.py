#!/usr/bin/python3
"""Speed and accuracy table of haulsim, measured side by side in one invocation.

Run by scripts/bench.sh. Every speed figure is a median of several runs on this
machine and is given beside its accuracy against a converged reference, and as a
ratio to the fixed-step RK4 baseline at 1 ms (solver.scheme = "rk4"), the common
practice of LTD codes. Rows:

  - the case-study trip (studies/tdeas_case/trip.toml) over a segment of SEGMENT_S
    simulated seconds, with the recorded controls of the default run replayed, so
    the solvers differ only in their integration: the default solver, RK4 at 1 ms,
    the default with the one-by-one kernels, rosenbrock2 (the default until
    rosenbrock2_midpoint replaced it), and the reference (rosenbrock2 at 0.01 kN and
    1e-6 m/s, cached in build/bench_cache), with the floor: the reference recomputed
    with the C80 wagons 1e-5 heavier;
  - the default's accuracy over an ensemble of draws (wagons 1e-5 k heavier), each
    with a reference of its own: the medians of the draws against the references'
    medians, and one draw against them; and rosenbrock2's over the same draws;
  - the whole trip with the default solver (wall time), against a reference with
    tolerances 100 times tighter replaying its controls, and that reference's floor;
    then over WHOLE_DRAWS draws, the median trip against the references' median trip;
    and rosenbrock2 on the same controls (its wall time against the
    default's, back to back) and draws;
  - sweep throughput with 1 and 2 threads, and the parallel efficiency;
  - a sweep of 8 whole trips on 2 threads, and the time 1,000 would take at its rate,
    with the default tolerances and with 2 kN and 2e-4 m/s;
  - peak resident memory of a 1,000-run and a 10,000-run scalar sweep.

Usage: bench_table.py BUILD_DIR [--runs N] [--segment S] [--quick] [--ensemble K] [--whole-draws K]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TRIP = os.path.join(ROOT, "studies", "tdeas_case", "trip.toml")


def compute_missing(jobs, what):
    """Runs the commands of JOBS, a list of (path, haulsim command writing path), whose
    path does not exist yet, two at a time; says WHAT once if there are any. haulsim
    writes a file whole or not at all, so a path that exists is a finished one."""
    todo = [(path, cmd) for path, cmd in jobs if not os.path.exists(path)]
    if todo:
        print(f"bench: computing {what} (once)...", file=sys.stderr)
    for i in range(0, len(todo), 2):
        procs = [subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for _path, cmd in todo[i:i + 2]]
        for proc in procs:
            _out, err = proc.communicate()
            if proc.returncode != 0:
                sys.exit(f"bench: {what}: a run exited {proc.returncode}:\n{err[-2000:]}")


def run(cmd, **kw):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    wall = time.perf_counter() - t0
    if p.returncode not in (0,):
        sys.exit(f"bench: {' '.join(cmd)} exited {p.returncode}:\n{p.stderr[-2000:]}")
    return wall, p


def peak_rss_kib(cmd):
    """Peak resident memory (KiB) of one child process (its own getrusage)."""
    code = ("import resource, subprocess, sys\n"
            "p = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, p.returncode)\n")
    out = subprocess.run([sys.executable, "-c", code] + cmd, stdout=subprocess.PIPE, text=True).stdout.split()
    if out[1] != "0":
        sys.exit(f"bench: {' '.join(cmd)} exited {out[1]}")
    return int(out[0])


class Trip:
    def __init__(self, path):
        f = h5py.File(path, "r")
        s, e = f["summary"], f["energy"]
        self.steps = int(s["steps"][()])
        self.time = float(s["trip_time"][()])
        self.n = f["train/mass"].shape[0]
        self.draft = float(s["max_draft_force"][()])
        self.buff = float(s["max_buff_force"][()])
        self.env_max = f["envelopes/connection_max_force"][:]
        self.env_min = f["envelopes/connection_min_force"][:]
        self.energy = {k: float(e[k][()]) for k in ("traction", "dynamic_brake", "propulsion_resistance",
                                                   "curving_resistance", "air_brake", "gravitational", "kinetic",
                                                   "draft_gear")}

    def envelope_differences(self, ref):
        """Each connection's envelope difference from ref (N): the larger of its draft and
        buff envelope differences."""
        return np.maximum(np.abs(self.env_max - ref.env_max), np.abs(self.env_min - ref.env_min))

    def envelope_errors(self, ref):
        """Each connection's envelope error against ref: envelope_differences relative to
        that connection's peak in ref (1 N at least)."""
        scale = np.maximum(np.maximum(np.abs(ref.env_max), np.abs(ref.env_min)), 1.0)
        return self.envelope_differences(ref) / scale

    def rms_envelope_error(self, ref):
        """The rms over all connections of envelope_errors."""
        e = self.envelope_errors(ref)
        return float(np.sqrt(np.mean(e ** 2))) if e.size else 0.0

    def dissipation_error(self, ref):
        """The draft-gear dissipation's error against ref, relative to its own value (1 J
        at least). The energy measure of errors() reads a term this small against a
        thousandth of the largest term, which hides its error."""
        g = ref.energy["draft_gear"]
        return abs(self.energy["draft_gear"] - g) / max(abs(g), 1.0)

    def errors(self, ref):
        """(peak draft, peak buff, worst connection envelope, worst energy term), relative."""
        # relative to the reference's peak (1 kN at least, for a trip without buff)
        d = abs(self.draft - ref.draft) / max(ref.draft, 1e3)
        b = abs(self.buff - ref.buff) / max(ref.buff, 1e3)
        env_all = self.envelope_errors(ref)
        env = float(np.max(env_all)) if env_all.size else 0.0
        # each term relative to itself, or to 1e-3 of the largest term when smaller (1 J at least)
        big = max(max(abs(v) for v in ref.energy.values()), 1e3)
        en = max(abs(self.energy[k] - ref.energy[k]) / max(abs(ref.energy[k]), 1e-3 * big) for k in ref.energy)
        return d, b, env, en


# the other Rosenbrock scheme, the default until rosenbrock2_midpoint took its place
# (docs/integration.md, "rosenbrock2_midpoint"), at the default tolerances
ROSENBROCK2 = ["--set", 'solver.scheme="rosenbrock2"']

# the references (the segment's and the whole trip's): rosenbrock2 with tolerances 100
# times tighter than the default; the scheme is pinned, so the references are the ones
# measured before the default changed, and no scheme is measured against itself
REFERENCE_TOLERANCES = ROSENBROCK2 + ["--set", "solver.force_tolerance_kN=0.01", "--set", "solver.tolerance_mps=1e-6",
                                      "--set", "solver.relative_tolerance=1e-6"]


def replayed_segment(hs, tmp, segment, extra=()):
    """Runs the first SEGMENT seconds of the trip with the default solver (and the
    --set arguments EXTRA), recording its controls in TMP, and returns the arguments
    that replay them over the segment."""
    seg = f"solver.max_time_s={segment:g}"
    controls = os.path.join(tmp, "controls.csv")
    run([hs, "run", TRIP, "-o", os.path.join(tmp, "rec.h5"), "-q", "--set", seg, "--record-controls", controls] +
        list(extra))
    return ["--set", "driving.mode=schedule", "--set", f'driving.schedule_file="{controls}"', "--set", seg]


# The ensemble's draws: the C80 wagons DRAW_STEP k heavier (1 kg in 100 t per k). Far
# below any engineering significance, yet large enough that the default solver's step
# sequence differs from draw to draw. Steps of 1e-7 k were used before (0.01 kg): they
# left the default's steps nearly alike, so its draws repeated one outcome while the
# references' did not, and the ensemble measured that one outcome (docs/integration.md,
# "Draws").
DRAW_STEP = 1e-5


def draw_mass(k):
    """--set arguments for draw k of an ensemble (none for k = 0)."""
    return ["--set", f"vehicle_types.C80.mass_t={100.0 * (1.0 + DRAW_STEP * k)!r}"] if k else []


def reference_path(cache, segment, stamp, k=0):
    """The cached reference of draw k for a segment and a binary (draw 0 is the
    reference of the table's first rows)."""
    draw = f"_draw{k}" if k else ""
    return os.path.join(cache, f"reference_{segment:g}s{draw}_{stamp}.h5")


class Median(Trip):
    """The draws of an ensemble as one trip: every figure that Trip's measures read
    (steps, peaks, each connection's envelope, each energy term) is the median over
    the draws. A poorly conditioned figure, such as one connection's envelope, is a
    spread of outcomes rather than one value; its median is what a tolerance can be
    said to converge."""

    STAT = staticmethod(np.median)

    def __init__(self, trips):  # pylint: disable=super-init-not-called
        stat = self.STAT
        self.steps = int(stat([t.steps for t in trips]))
        self.time = trips[0].time
        self.n = trips[0].n
        self.draft = float(stat([t.draft for t in trips]))
        self.buff = float(stat([t.buff for t in trips]))
        self.env_max = stat([t.env_max for t in trips], axis=0)
        self.env_min = stat([t.env_min for t in trips], axis=0)
        self.energy = {k: float(stat([t.energy[k] for t in trips])) for k in trips[0].energy}


class Mean(Median):
    """The same with the mean over the draws. Some connections' envelopes fall in two
    modes from draw to draw (a run-in that does or does not reach them at full
    strength). Their median jumps between the modes with the count of draws in each;
    their mean moves by a twelfth of the gap per draw (12 draws). So the mean trip's
    worst envelope is the steadier figure of the two; both are reported."""

    STAT = staticmethod(np.mean)


def ensemble_errors(draws, refs):
    """Errors of an ensemble against its references' (same draws, same controls):
    (peak draft, peak buff, worst envelope, rms of the envelopes, worst energy term,
    draft-gear dissipation) of the median trip against the references' median trip,
    then (peak buff, worst envelope) of one draw against it, the median over the draws,
    and last the worst envelope of the mean trip against the references' mean trip.
    The first six are what the tolerance leaves in the outcome's centre; the next two
    are what one run may be off, the trip's own spread included."""
    m, r = Median(draws), Median(refs)
    d, b, env, en = m.errors(r)
    one = np.array([t.errors(r)[1:3] for t in draws])
    env_mean = Mean(draws).errors(Mean(refs))[2]
    return (d, b, env, m.rms_envelope_error(r), en, m.dissipation_error(r),
            float(np.median(one[:, 0])), float(np.median(one[:, 1])), env_mean)


def halves_resolution(refs):
    """What an ensemble's median (and mean) trip resolves: the worst envelope
    difference between the median trips of the even and the odd draws of REFS, then
    the same for their mean trips. Two halves of one ensemble of references differ
    only by the trip's own sensitivity, so a difference of this size between rows
    is not resolved."""
    even, odd = refs[0::2], refs[1::2]
    return Median(even).errors(Median(odd))[2], Mean(even).errors(Mean(odd))[2]


CACHE_NAME = re.compile(r"_(\d+)(?:_[0-9a-f]{10})?\.h5$")  # ..._STAMP.h5 or ..._STAMP_SETHASH.h5


def prune_cache(cache, stamp):
    """Removes the cached trips of other binaries from CACHE: their names carry the
    mtime of the haulsim that computed them, so no later binary can use them. Returns
    the bytes freed."""
    freed = 0
    for name in os.listdir(cache):
        m = CACHE_NAME.search(name)
        if m and int(m.group(1)) != stamp:
            path = os.path.join(cache, name)
            freed += os.path.getsize(path)
            os.remove(path)
    return freed


def pct(x):
    return f"{100.0 * x:.3f} %"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build")
    ap.add_argument("--runs", type=int, default=3, help="repeats for each median (default 3)")
    ap.add_argument("--segment", type=float, default=600.0, help="simulated seconds of the trip segment (default 600)")
    ap.add_argument("--quick", action="store_true", help="skip the whole trip and the 10,000-run memory sweep")
    ap.add_argument("--whole-draws", type=int, default=4,
                    help="draws of the whole trip for its median trip (default 4; 1 for none)")
    ap.add_argument("--ensemble", type=int, default=7,
                    help="draws for the default's accuracy medians (default 7; 1 for the first draw alone)")
    a = ap.parse_args()
    if a.whole_draws < 1 or a.ensemble < 1 or a.runs < 1:
        ap.error("--runs, --ensemble and --whole-draws: allowed: 1 or more")
    hs = os.path.join(a.build, "haulsim")
    cache = os.path.join(a.build, "bench_cache")
    os.makedirs(cache, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="haulsim_bench.")

    # the controls of the default run, replayed by every solver
    replay = replayed_segment(hs, tmp, a.segment)

    # reference: tolerances 100 times tighter than the default (cached by segment
    # length and binary time); and the same with the C80 wagons 1e-5 heavier (1 kg in
    # 100 t: the ensemble's draw 1, shared with it), whose difference from the
    # reference is the floor below which no solver's error means anything: the
    # conditioning of the trip itself
    stamp = int(os.path.getmtime(hs))
    freed = prune_cache(cache, stamp)
    if freed:
        print(f"bench: removed {freed / 2**20:.0f} MiB of earlier binaries' references from {cache}", file=sys.stderr)
    tight = REFERENCE_TOLERANCES
    # the reference and its floor (draw 1, the wagons 1e-5 heavier), two at a time
    paths = {name: (reference_path(cache, a.segment, stamp, k), k) for name, k in (("reference", 0), ("perturbed", 1))}
    compute_missing([(path, [hs, "run", TRIP, "-o", path, "-q"] + replay + tight + draw_mass(k))
                     for path, k in paths.values()], f"the reference and its floor for {a.segment:g} s")
    refs = {name: Trip(path) for name, (path, _k) in paths.items()}
    ref = refs["reference"]

    # the default and the RK4 baseline alternate, run by run, so that a change of the
    # machine's speed falls on both alike; the speed-up is the median of the pairs'
    # ratios, each pair measured back to back
    # (the third row: the default with the one-by-one code of processors without AVX2,
    # HAULSIM_KERNELS=scalar; its results are the default's to the bit)
    scalar_env = dict(os.environ, HAULSIM_KERNELS="scalar")
    solvers = [("default (ros2_midpoint, 1 kN, 1e-4)", [], None),
               ("RK4, fixed 1 ms (baseline)", ["--set", "solver.scheme=rk4", "--set", "solver.adaptive=false",
                                               "--set", "solver.step_s=0.001", "--set", "solver.min_step_s=1e-6"],
                None),
               ("default, kernels one by one", [], scalar_env),
               ("rosenbrock2, 1 kN, 1e-4 m/s", ROSENBROCK2, None)]
    seg_walls = [[] for _ in solvers]
    seg_out = [os.path.join(tmp, f"t{k}.h5") for k in range(len(solvers))]
    for _ in range(a.runs):
        for k, (_label, extra, env) in enumerate(solvers):
            w, _p = run([hs, "run", TRIP, "-o", seg_out[k], "-q"] + replay + extra, env=env)
            seg_walls[k].append(w)
    cases = [(label, statistics.median(seg_walls[k]), Trip(seg_out[k])) for k, (label, _e, _v) in enumerate(solvers)]
    if not np.array_equal(cases[2][2].env_max, cases[0][2].env_max) or cases[2][2].steps != cases[0][2].steps:
        sys.exit("bench: HAULSIM_KERNELS=scalar gave another trip than the default (the kernels must agree to the bit)")
    speedup = [statistics.median(rk / w for w, rk in zip(seg_walls[k], seg_walls[1])) for k in range(len(solvers))]
    print(f"\nhaulsim speed and accuracy ({os.cpu_count()} cores; medians of {a.runs} runs; "
          f"case-study trip, first {a.segment:g} s, recorded controls replayed)\n")
    hdr = (f"{'solver':34s} {'wall s':>8s} {'sim s/wall s':>12s} {'vs RK4':>8s} {'steps':>9s} {'veh-steps/s':>12s} "
           f"{'peak draft':>11s} {'peak buff':>11s} {'worst env.':>11s} {'energy':>10s}")
    print(hdr)
    print("-" * len(hdr))
    for (label, wall, t), up in zip(cases, speedup):
        d, b, env, en = t.errors(ref)
        print(f"{label:34s} {wall:8.2f} {t.time / wall:12.0f} {up:7.1f}x {t.steps:9d} "
              f"{t.steps * t.n / wall:12.3e} {pct(d):>11s} {pct(b):>11s} {pct(env):>11s} {pct(en):>10s}")
    d, b, env, en = refs["perturbed"].errors(ref)
    print(f"{'reference (0.01 kN, 1e-6 m/s)':34s} {'':8s} {'':12s} {'':8s} {ref.steps:9d}")
    print(f"{'floor: reference, wagons +1e-5':34s} {'':8s} {'':12s} {'':8s} {refs['perturbed'].steps:9d} {'':12s} "
          f"{pct(d):>11s} {pct(b):>11s} {pct(env):>11s} {pct(en):>10s}")
    print("  errors against the reference: peak draft and buff force, the worst connection's force envelope"
          " (relative to that connection's peak), the worst energy term; the floor row is the reference\n"
          "  recomputed with the C80 wagons 1e-5 heavier: differences of that size are the trip's own sensitivity\n"
          "  vs RK4: the median of the runs' back-to-back ratios (" +
          ", ".join(f"{rk / w:.1f}x" for w, rk in zip(seg_walls[0], seg_walls[1])) + ")\n"
          "  kernels one by one (HAULSIM_KERNELS=scalar, as on a processor without AVX2): the default's results to the"
          " bit; its wall time over the default's, run by run: " +
          ", ".join(f"{sc / w:.3f}" for w, sc in zip(seg_walls[0], seg_walls[2])) +
          f" (median {statistics.median(sc / w for w, sc in zip(seg_walls[0], seg_walls[2])):.3f})")

    # One run's envelope and buff errors are single draws of poorly conditioned
    # quantities (docs/integration.md, "Draws"): the default again on ENSEMBLE - 1 more
    # draws, the C80 wagons 1e-5 k heavier (k = 1, 2, ...), and a reference for each
    # (cached like the first, computed two at a time). The medians over the draws are
    # compared, and one draw against the references' medians
    if a.ensemble > 1:
        draws, refs_k = [cases[0][2]], [ref]
        ref_paths = [(reference_path(cache, a.segment, stamp, k), draw_mass(k)) for k in range(1, a.ensemble)]
        compute_missing([(path, [hs, "run", TRIP, "-o", path, "-q"] + replay + tight + mass)
                         for path, mass in ref_paths], f"the references of {a.ensemble - 1} more draws")
        r2_draws = [cases[3][2]]
        for k, (path, mass) in enumerate(ref_paths, start=1):
            out = os.path.join(tmp, f"draw{k}.h5")
            run([hs, "run", TRIP, "-o", out, "-q"] + replay + mass)
            draws.append(Trip(out))
            out = os.path.join(tmp, f"r2_draw{k}.h5")
            run([hs, "run", TRIP, "-o", out, "-q"] + replay + mass + ROSENBROCK2)
            r2_draws.append(Trip(out))
            refs_k.append(Trip(path))
        e = ensemble_errors(draws, refs_k)
        em = ensemble_errors(r2_draws, refs_k)
        floor = ensemble_errors(refs_k, refs_k)
        print(f"\ndefault solver over {a.ensemble} draws (C80 wagons 1e-5 k heavier, k = 0 to {a.ensemble - 1}), "
              f"against the references of the same draws:")
        print(f"  medians of the draws against the references' medians: peak draft {pct(e[0])}, peak buff {pct(e[1])}, "
              f"worst envelope {pct(e[2])}, rms of the envelopes {pct(e[3])}, energy {pct(e[4])}, "
              f"draft-gear dissipation {pct(e[5])}; the mean trip's worst envelope {pct(e[8])}")
        print(f"  one draw against the references' medians (median over the draws): peak buff {pct(e[6])}, "
              f"worst envelope {pct(e[7])}")
        print(f"  the references' own draws against their medians (the floor): peak buff {pct(floor[6])}, "
              f"worst envelope {pct(floor[7])}")
        print("  peak buff, draw by draw: " + ", ".join(f"{t.buff / 1e3:.1f}" for t in draws) + " kN; references: " +
              ", ".join(f"{t.buff / 1e3:.1f}" for t in refs_k) + " kN")
        print(f"  rosenbrock2 over the same draws ({statistics.median(t.steps for t in r2_draws):.0f} steps "
              f"in the median, the default {statistics.median(t.steps for t in draws):.0f}): peak draft {pct(em[0])}, "
              f"peak buff {pct(em[1])}, worst envelope {pct(em[2])}, rms of the envelopes {pct(em[3])}, energy "
              f"{pct(em[4])}, draft-gear dissipation {pct(em[5])}, the mean trip's worst envelope {pct(em[8])}; "
              f"one draw: peak buff {pct(em[6])}, worst envelope {pct(em[7])}")

    if not a.quick:
        # the whole trip, recording its controls (a replay is bit-identical to the run),
        # against a reference with tolerances 100 times tighter replaying them (16 times
        # until rosenbrock2_midpoint was added: those were 5 to 6 % off at connections 34
        # and 35, docs/integration.md), and its
        # floor (as scripts/check_accuracy.py does); both cached by binary time
        whole_ctl = os.path.join(tmp, "whole_controls.csv")
        walls = []
        for _ in range(a.runs):
            w, _p = run([hs, "run", TRIP, "-o", os.path.join(tmp, "whole.h5"), "-q", "--record-controls", whole_ctl])
            walls.append(w)
        whole = Trip(os.path.join(tmp, "whole.h5"))
        whole_replay = ["--set", "driving.mode=schedule", "--set", f'driving.schedule_file="{whole_ctl}"']
        # the references of the whole trip's draws (draw 1, the C80 wagons 1e-5 heavier,
        # is the floor), two at a time, before any timing below
        whole_refs = [os.path.join(cache, f"whole_reference{f'_draw{k}' if k else ''}_{stamp}.h5")
                      for k in range(max(2, a.whole_draws))]
        compute_missing([(path, [hs, "run", TRIP, "-o", path, "-q"] + whole_replay + tight + draw_mass(k))
                         for k, path in enumerate(whole_refs)], "the whole trip's references")
        wrefs = [Trip(p) for p in whole_refs]
        wref, wpert = wrefs[0], wrefs[1]
        med = statistics.median(walls)
        print(f"\nwhole case-study trip, default solver: median {med:.2f} s wall "
              f"for {whole.time:.0f} s simulated ({whole.steps} steps, {whole.time / med:.0f}x real time, "
              f"{whole.steps * whole.n / med:.3e} vehicle-steps/s)")
        d, b, env, en = whole.errors(wref)
        fd, fb, fenv, fen = wpert.errors(wref)
        print(f"  against a reference 100 times tighter ({wref.steps} steps, its controls replayed): peak draft "
              f"{pct(d)}, peak buff {pct(b)}, worst envelope {pct(env)}, energy {pct(en)}\n"
              f"  floor (that reference, C80 wagons +1e-5): peak draft {pct(fd)}, peak buff {pct(fb)}, "
              f"worst envelope {pct(fenv)}, energy {pct(fen)}")
        if a.whole_draws > 1:
            wdraws = [whole]
            for k in range(1, a.whole_draws):
                out = os.path.join(tmp, f"whole_draw{k}.h5")
                run([hs, "run", TRIP, "-o", out, "-q"] + whole_replay + draw_mass(k))
                wdraws.append(Trip(out))
            e = ensemble_errors(wdraws, wrefs[:a.whole_draws])
            floor = ensemble_errors(wrefs[:a.whole_draws], wrefs[:a.whole_draws])
            print(f"  over {a.whole_draws} draws (C80 wagons 1e-5 k heavier), the median trip against the references' "
                  f"median trip: peak draft {pct(e[0])}, peak buff {pct(e[1])}, worst envelope {pct(e[2])}, rms of "
                  f"the envelopes {pct(e[3])}, energy {pct(e[4])}, draft-gear dissipation {pct(e[5])}, the mean trip's "
                  f"worst envelope {pct(e[8])}; one draw: peak "
                  f"buff {pct(e[6])}, worst envelope {pct(e[7])}; the references' own draws: {pct(floor[6])} and "
                  f"{pct(floor[7])}")

        # rosenbrock2 over the whole trip, replaying the same controls, timed
        # alternately with the default replaying them (a replay is the default's run to
        # the bit), and over the same draws
        walls_d, walls_r2 = [], []
        for _ in range(a.runs):
            w, _p = run([hs, "run", TRIP, "-o", os.path.join(tmp, "whole_replay.h5"), "-q"] + whole_replay)
            walls_d.append(w)
            w, _p = run([hs, "run", TRIP, "-o", os.path.join(tmp, "whole_r2.h5"), "-q"] + whole_replay + ROSENBROCK2)
            walls_r2.append(w)
        wr2 = Trip(os.path.join(tmp, "whole_r2.h5"))
        d, b, env, en = wr2.errors(wref)
        print(f"  rosenbrock2 (1 kN, 1e-4 m/s), the same controls: median {statistics.median(walls_r2):.2f} s "
              f"wall ({wr2.steps} steps), {statistics.median(x / y for x, y in zip(walls_r2, walls_d)):.2f} of the "
              f"default's wall time (back-to-back pairs: " +
              ", ".join(f"{x / y:.2f}" for x, y in zip(walls_r2, walls_d)) + f"); against the reference: peak draft "
              f"{pct(d)}, peak buff {pct(b)}, worst envelope {pct(env)}, energy {pct(en)}")
        if a.whole_draws > 1:
            r2_whole = [wr2]
            for k in range(1, a.whole_draws):
                out = os.path.join(tmp, f"whole_r2_draw{k}.h5")
                run([hs, "run", TRIP, "-o", out, "-q"] + whole_replay + draw_mass(k) + ROSENBROCK2)
                r2_whole.append(Trip(out))
            e = ensemble_errors(r2_whole, wrefs[:a.whole_draws])
            print(f"  over the same {a.whole_draws} draws, its median trip: peak draft {pct(e[0])}, peak buff "
                  f"{pct(e[1])}, worst envelope {pct(e[2])}, rms of the envelopes {pct(e[3])}, energy {pct(e[4])}, "
                  f"draft-gear dissipation {pct(e[5])}, the mean trip's worst envelope {pct(e[8])}; one draw: peak buff "
                  f"{pct(e[6])}, worst envelope {pct(e[7])}")

    # sweep throughput with 1 and 2 threads: 64 DP emergency stops, about 6 s on 2
    # threads (16 stops, 2 s, let the machine's swings move single pairs by 10 points)
    n_stops = 64
    study = os.path.join(tmp, "threads.toml")
    with open(study, "w") as f:
        f.write(f'scenario = "{os.path.join(ROOT, "studies", "emergency_stop", "dp.toml")}"\n'
                'set = ["solver.max_time_s=60", "solver.output_interval_s=5"]\nseed = 1\ndesign = "lhs"\n'
                f'samples = {n_stops}\noutputs = ["max_buff_force", "max_draft_force"]\n'
                '[[parameter]]\npath = "draft_gears.MT2.slack_mm"\nmin = 5.0\nmax = 25.0\n')

    def sweep_wall(th):
        w, _p = run([hs, "sweep", study, "-o", os.path.join(tmp, f"th{th}.h5"), "-q", "--overwrite", "--threads", str(th)])
        return w

    # 1 and 2 threads alternate, starting and ending on 1 thread (1, 2, 1, 2, ..., 1);
    # each 2-thread run is compared with the mean of the 1-thread runs either side of
    # it, so that a steady drift of the machine's speed (other jobs) cancels; the
    # efficiency is the median of those ratios
    one = [sweep_wall(1)]
    two = []
    for _ in range(a.runs):
        two.append(sweep_wall(2))
        one.append(sweep_wall(1))
    ratios = [0.5 * (one[k] + one[k + 1]) / (2.0 * two[k]) for k in range(a.runs)]
    rate = {1: n_stops / statistics.median(one), 2: n_stops / statistics.median(two)}
    eff = statistics.median(ratios)
    print(f"\nsweep of {n_stops} DP emergency stops: {rate[1]:.2f} runs/s on 1 thread, {rate[2]:.2f} runs/s on 2 "
          f"threads, parallel efficiency {100 * eff:.0f} % (median of {a.runs} 2-thread runs, each against the "
          "1-thread runs either side: " + ", ".join(f"{100 * r:.0f} %" for r in ratios) + ")")

    if not a.quick:
        # a sweep of whole trips on 2 threads, scalar outputs only (no histories), as a
        # 1,000-trip study would run: its time per trip, and that of 1,000 trips
        n_trips = 8
        whole_study = os.path.join(tmp, "whole_sweep.toml")
        with open(whole_study, "w") as f:
            f.write(f'scenario = "{TRIP}"\nseed = 1\ndesign = "lhs"\nsamples = {n_trips}\n'
                    'outputs = ["max_buff_force", "max_draft_force", "kinetic", "balance_residual"]\n'
                    '[[parameter]]\npath = "draft_gears.MT2.slack_mm"\nmin = 8.8\nmax = 10.8\n')
        # and the same sweep with the looser tolerances docs/integration.md offers for
        # sweeps that read distributions only (not the default), alternating
        loose = ["--set", 'set=["solver.force_tolerance_kN=2", "solver.tolerance_mps=2e-4"]']
        walls = {"default": [], "loose": []}
        for _ in range(2):
            for name, extra in (("default", []), ("loose", loose)):
                w, _p = run([hs, "sweep", whole_study, "-o", os.path.join(tmp, "whole_sweep.h5"), "-q", "--overwrite",
                             "--threads", "2"] + extra)
                walls[name].append(w)
        w, wl = min(walls["default"]), min(walls["loose"])
        print(f"\nsweep of {n_trips} whole case-study trips (MT2 slack 8.8 to 10.8 mm), 2 threads, scalar outputs: "
              f"{w:.1f} s wall, {w / n_trips:.2f} s per trip; 1,000 trips at that rate: {1000 * w / n_trips / 60:.0f} min")
        print(f"  the same at 2 kN and 2e-4 m/s (not the default; docs/integration.md): {wl:.1f} s wall, "
              f"{wl / w:.2f} of the default's; 1,000 trips at that rate: {1000 * wl / n_trips / 60:.0f} min "
              f"(the faster of two alternating runs each: " + ", ".join(f"{x:.1f}" for x in walls["default"]) +
              " s and " + ", ".join(f"{x:.1f}" for x in walls["loose"]) + " s)")

    # peak memory of scalar sweeps
    mem = {}
    for n in ((1000,) if a.quick else (1000, 10000)):
        s = os.path.join(tmp, f"mem{n}.toml")
        with open(s, "w") as f:
            f.write(f'scenario = "{os.path.join(ROOT, "studies", "impact", "impact_5kmh.toml")}"\n'
                    'set = ["solver.max_time_s=0.3", "solver.output_interval_s=0.1"]\nseed = 1\n'
                    f'design = "monte_carlo"\nsamples = {n}\noutputs = ["max_buff_force", "max_abs_acceleration"]\n'
                    '[[parameter]]\npath = "draft_gears.MT2.slack_mm"\nmin = 5.0\nmax = 25.0\n')
        mem[n] = peak_rss_kib([hs, "sweep", s, "-o", os.path.join(tmp, f"mem{n}.h5"), "-q", "--threads", "2"])
    line = ", ".join(f"{n} runs {mem[n] / 1024:.1f} MiB" for n in mem)
    if 10000 in mem:
        line += f"; ratio {mem[10000] / mem[1000]:.2f}"
    print(f"\npeak resident memory of a scalar sweep (two-wagon impacts): {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
