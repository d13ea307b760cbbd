#!/usr/bin/python3
"""How accurate is one haulsim trip? Reruns it with tighter tolerances and reports.

Usage:
    check_accuracy.py SCENARIO.toml [--set PATH=VALUE ...] [--haulsim PATH]
                      [--levels N] [--factor F] [--spread K] [--models M] [--jobs J] [--keep DIR]

The scenario is run as set (with any --set overrides), recording its controls. Then
the same controls are replayed at tolerances F, F^2, ... times tighter (every one of
solver.force_tolerance_kN, solver.tolerance_mps and solver.relative_tolerance), so
the runs differ only in their integration, not in what the driver did. The tightest
run is the reference. Last, the reference is recomputed with every wagon type 1e-5
heavier (1 kg in 100 t): how far that moves the results is the floor, the
conditioning of the trip itself, below which no difference means anything
(docs/integration.md). The run as set is also repeated with the wagons 1e-5 heavier:
how far that moves it shows whether its error is a bias or a draw of the trip's
sensitivity at that tolerance. With --spread K it is repeated K times (wagons 1e-5 to
K x 1e-5 heavier), and the spread of its peaks is printed: the band a single run at
that tolerance falls in. (Smaller changes, 1e-6 and 1e-7 as used before, can leave the
run as set taking nearly the same steps, so that its twins repeat one outcome.)

One model's envelope and peak errors are single draws of poorly conditioned
quantities. With --models M the errors are also taken over an ensemble: M - 1 more
models, every wagon type 1e-5 m heavier for model m = 1 .. M - 1, each with its run
as set and its own reference (the tightest level), replaying the same controls. The
medians and the largest errors over the M models are printed, each model against its
own reference; then the median trip of the models (each peak, envelope and energy
term the median over them) against the references' median trip, which is what the
tolerance leaves once the draws' scatter is taken out; and how far the models'
references lie from the first one's: the trip's own conditioning. (Model 1 is the
perturbed twin and its reference the floor, and --spread's twins are the models: each
such run is made once.)

Printed for every run: its steps and wall time; the peak draft and buff forces; and
against the reference the errors of those peaks, of the worst connection's force
envelope (relative to that connection's peak; with that connection and the error in
kN), the largest envelope error of any connection in kN, the worst energy term, and
the draft-gear dissipation's own error (the energy measure reads a term that small
against a thousandth of the largest one).

Only the adaptive Rosenbrock schemes (rosenbrock2_midpoint, the default, and rosenbrock2) have
tolerances; other schemes are refused.
Exit status: 0 done; 1 a haulsim run failed (its message is shown); 2 bad arguments.
"""
import argparse
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_table  # noqa: E402  (Trip and its error measures)

PROG = "check_accuracy.py"
TOLERANCES = ("force_tolerance_kN", "tolerance_mps", "relative_tolerance")
PERTURBATION = bench_table.DRAW_STEP  # 1e-5 a step: the floor, the twin, --spread and --models


class Failure(Exception):
    pass


def run_haulsim(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise Failure(f"{' '.join(cmd)}\nexited {p.returncode}:\n{p.stderr.strip()[-3000:]}")
    return wall, p.stdout


def resolved_scenario(hs, scenario, sets):
    """Every value in force, as haulsim resolves it (--print-config)."""
    _, out = run_haulsim([hs, "run", scenario] + sets + ["--print-config"])
    try:
        return tomllib.loads(out)
    except tomllib.TOMLDecodeError as e:
        raise Failure(f"cannot read the configuration haulsim printed: {e}")


def wagon_types(trip_path):
    with h5py.File(trip_path, "r") as f:
        types = f["train/vehicle_type"].asstr()[:]
        loco = f["train/is_locomotive"][:]
    return sorted({t for t, l in zip(types, loco) if not l})


def masses(trip_path):
    with h5py.File(trip_path, "r") as f:
        return f["train/mass"][:]


def pct(x):
    return f"{100.0 * x:.3f} %"


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="scenario TOML file")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="override a scenario value, as for haulsim run (repeatable)")
    ap.add_argument("--haulsim", default=os.path.join(os.path.dirname(HERE), "build", "haulsim"),
                    help="the haulsim binary (default: build/haulsim of this checkout)")
    ap.add_argument("--levels", type=int, default=3,
                    help="runs from the tolerances as set to the reference (default 3, at least 2)")
    ap.add_argument("--factor", type=float, default=4.0,
                    help="how much tighter each level is than the one before (default 4, more than 1)")
    ap.add_argument("--spread", type=int, default=1, metavar="K",
                    help="repeat the run as set with the wagons 1e-5, 2e-5, ..., K x 1e-5 heavier and print the "
                         "spread of its peaks (default 1: one such run; 2 or more for the spread)")
    ap.add_argument("--models", type=int, default=1, metavar="M",
                    help="errors over M models, every wagon type 1e-5 m heavier for model m, each against its own "
                         "reference (default 1: the scenario alone)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--keep", metavar="DIR", help="keep the trip files in DIR (created; must not exist)")
    a = ap.parse_args(argv)
    if a.levels < 2:
        ap.error(f"--levels {a.levels}: allowed: 2 or more")
    if not a.factor > 1.0:
        ap.error(f"--factor {a.factor:g}: allowed: more than 1")
    if not 1 <= a.spread <= 100:
        ap.error(f"--spread {a.spread}: allowed: 1 to 100")
    if not 1 <= a.models <= 100:
        ap.error(f"--models {a.models}: allowed: 1 to 100")
    if a.jobs < 1:
        ap.error(f"--jobs {a.jobs}: allowed: 1 or more")
    if not os.path.isfile(a.haulsim):
        ap.error(f"--haulsim {a.haulsim}: no such file (build first: cmake --build build)")
    if a.keep and os.path.exists(a.keep):
        ap.error(f"--keep {a.keep}: already exists (allowed: a new directory)")
    sets = [x for s in a.set for x in ("--set", s)]

    tmp = tempfile.mkdtemp(prefix="haulsim_accuracy.")
    try:
        cfg = resolved_scenario(a.haulsim, a.scenario, sets)
        sol = cfg.get("solver", {})
        if sol.get("scheme") not in ("rosenbrock2", "rosenbrock2_midpoint") or not sol.get("adaptive", True):
            raise Failure(f"{a.scenario}: solver.scheme = {sol.get('scheme')!r}, adaptive = {sol.get('adaptive')}: "
                          "only the adaptive Rosenbrock schemes (rosenbrock2_midpoint, rosenbrock2) have tolerances "
                          "to tighten")
        base = {k: float(sol[k]) for k in TOLERANCES}

        # the run as set, recording its controls
        controls = os.path.join(tmp, "controls.csv")
        first = os.path.join(tmp, "level0.h5")
        wall0, _ = run_haulsim([a.haulsim, "run", a.scenario, "-o", first, "-q"] + sets +
                               ["--record-controls", controls])
        replay = ["--set", "driving.mode=schedule", "--set", f'driving.schedule_file="{controls}"']

        def tightened(k):
            return [x for key in TOLERANCES for x in ("--set", f"solver.{key}={base[key] / a.factor ** k:.17g}")]

        jobs = []  # (label, path, extra arguments)
        for k in range(1, a.levels):
            jobs.append((k, os.path.join(tmp, f"level{k}.h5"), tightened(k)))
        ref_k = a.levels - 1
        wagon_mass_t = {t: float(m) for t in wagon_types(first)
                        if (m := cfg.get("vehicle_types", {}).get(t, {}).get("mass_t")) is not None}

        def perturbed(k):
            """Every wagon type k PERTURBATION heavier ([] when the scenario has none)."""
            return [x for t, m in wagon_mass_t.items()
                    for x in ("--set", f"vehicle_types.{t}.mass_t={m * (1.0 + k * PERTURBATION):.17g}")]

        pert = perturbed(1)
        if pert:
            jobs.append(("floor", os.path.join(tmp, "floor.h5"), tightened(ref_k) + pert))
            jobs.append(("moved", os.path.join(tmp, "moved.h5"), pert))
            for k in range(2, a.spread + 1):
                jobs.append((f"moved{k}", os.path.join(tmp, f"moved{k}.h5"), perturbed(k)))
            for k in range(1, a.models):
                model = perturbed(k)
                jobs.append((f"model{k}_ref", os.path.join(tmp, f"model{k}_ref.h5"), tightened(ref_k) + model))
                jobs.append((f"model{k}", os.path.join(tmp, f"model{k}.h5"), model))

        # runs asked for twice (the floor is model 1's reference, the twin is model 1,
        # --spread's twins are the models) are run once; the others are linked to it
        first_of = {}
        for label, path, extra in jobs:
            first_of.setdefault(tuple(extra), (label, path))
        walls = {0: wall0}
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            futs = {ex.submit(run_haulsim, [a.haulsim, "run", a.scenario, "-o", path, "-q"] + sets + replay + extra):
                    label for label, path, extra in jobs if first_of[tuple(extra)][0] == label}
            for fut in concurrent.futures.as_completed(futs):
                walls[futs[fut]] = fut.result()[0]
        for label, path, extra in jobs:
            same, same_path = first_of[tuple(extra)]
            if same != label:
                os.link(same_path, path)
                walls[label] = walls[same]

        trips = {0: bench_table.Trip(first)}
        for label, path, _ in jobs:
            trips[label] = bench_table.Trip(path)
        floor_ok = "floor" in trips and not np.array_equal(masses(os.path.join(tmp, "floor.h5")), masses(first))
        if not floor_ok:
            for label in [x for x in trips if isinstance(x, str) and x.startswith(("moved", "model"))]:
                trips.pop(label)
        ref = trips[ref_k]

        print(f"{PROG}: {a.scenario}, {trips[0].time:g} s simulated, controls of the first run replayed in the others")
        print("tolerances as set: " + ", ".join(f"solver.{k} = {base[k]:g}" for k in TOLERANCES))
        print()
        head = f"{'run':32s} {'steps':>10s} {'wall':>8s} {'draft kN':>9s} {'buff kN':>9s}   " \
               f"{'errors: draft':>13s} {'buff':>9s} {'envelope':>9s} {'(conn':>6s} {'kN)':>7s} " \
               f"{'max kN':>7s} {'energy':>9s} {'gear diss.':>10s}"
        print(head)
        rows = [(k, f"tolerances / {a.factor ** k:g}" + (" (as set)" if k == 0 else "") +
                 (" = reference" if k == ref_k else "")) for k in range(a.levels)]
        if floor_ok:
            rows.append(("floor", f"reference, wagons {PERTURBATION:g} heavier"))
            rows.append(("moved", f"as set, wagons {PERTURBATION:g} heavier"))
        for label, name in rows:
            t = trips[label]
            line = f"{name:32s} {t.steps:10d} {walls[label]:7.2f}s {t.draft / 1e3:9.1f} {t.buff / 1e3:9.1f}   "
            if label == ref_k:
                line += f"{'':>13s}"
            else:
                d, b, env, en = t.errors(ref)
                e_rel = t.envelope_errors(ref)
                e_abs = t.envelope_differences(ref) / 1e3
                worst = int(np.argmax(e_rel)) if e_rel.size else -1
                w_kN = e_abs[worst] if e_rel.size else 0.0
                line += f"{pct(d):>13s} {pct(b):>9s} {pct(env):>9s} {worst:6d} {w_kN:7.1f} " \
                        f"{(np.max(e_abs) if e_abs.size else 0.0):7.1f} {pct(en):>9s} " \
                        f"{pct(t.dissipation_error(ref)):>10s}"
            print(line)
        print()
        d, b, env, en = trips[0].errors(ref)
        print(f"As set, against the reference: peak draft {pct(d)}, peak buff {pct(b)}, worst envelope {pct(env)}, "
              f"energy {pct(en)} (the draft-gear dissipation on its own {pct(trips[0].dissipation_error(ref))}).")
        if floor_ok:
            fd, fb, fenv, fen = trips["floor"].errors(ref)
            print(f"The floor (the reference moved by wagons {PERTURBATION:g} heavier): peak draft {pct(fd)}, "
                  f"peak buff {pct(fb)}, worst envelope {pct(fenv)}, energy {pct(fen)}.")
            md, mb, menv, men = trips["moved"].errors(trips[0])
            print(f"The run as set moved by: peak draft {pct(md)}, peak buff {pct(mb)}, worst envelope {pct(menv)}, "
                  f"energy {pct(men)}, with its wagons {PERTURBATION:g} heavier.")
            if a.spread >= 2:
                ens = [trips[0], trips["moved"]] + [trips[f"moved{k}"] for k in range(2, a.spread + 1)]
                dr = np.array([t.draft for t in ens]) / 1e3
                bu = np.array([t.buff for t in ens]) / 1e3
                emax = np.array([t.env_max for t in ens]) / 1e3
                emin = np.array([t.env_min for t in ens]) / 1e3
                band = np.max(np.maximum(emax.max(0) - emax.min(0), emin.max(0) - emin.min(0))) if emax.size else 0.0
                print(f"Spread of the run as set over {len(ens)} runs (wagons 0 to {a.spread * PERTURBATION:g} heavier): "
                      f"peak draft {dr.min():.1f} to {dr.max():.1f} kN (median {np.median(dr):.1f}), peak buff "
                      f"{bu.min():.1f} to {bu.max():.1f} kN (median {np.median(bu):.1f}); the widest connection "
                      f"envelope band {band:.1f} kN; reference: {ref.draft / 1e3:.1f} and {ref.buff / 1e3:.1f} kN.")
            if a.models >= 2:
                members = [(trips[0], ref)] + [(trips[f"model{k}"], trips[f"model{k}_ref"]) for k in range(1, a.models)]
                e = np.array([list(t.errors(r)) + [t.rms_envelope_error(r), t.dissipation_error(r)]
                              for t, r in members])
                med, top = np.median(e, axis=0), np.max(e, axis=0)
                print(f"Over {a.models} models (every wagon type 0 to {(a.models - 1) * PERTURBATION:g} heavier), "
                      f"each as set against its own reference, median (largest): peak draft {pct(med[0])} "
                      f"({pct(top[0])}), peak buff {pct(med[1])} ({pct(top[1])}), worst envelope {pct(med[2])} "
                      f"({pct(top[2])}), rms of the envelopes {pct(med[4])} ({pct(top[4])}), energy {pct(med[3])} "
                      f"({pct(top[3])}), the draft-gear dissipation on its own {pct(med[5])} ({pct(top[5])}).")
                m = bench_table.ensemble_errors([t for t, _r in members], [r for _t, r in members])
                print(f"The models' median trip against their references' median trip: peak draft {pct(m[0])}, "
                      f"peak buff {pct(m[1])}, worst envelope {pct(m[2])}, rms of the envelopes {pct(m[3])}, "
                      f"energy {pct(m[4])}, the draft-gear dissipation on its own {pct(m[5])}.")
                c = np.array([list(trips[f"model{k}_ref"].errors(ref)) + [trips[f"model{k}_ref"].rms_envelope_error(ref)]
                              for k in range(1, a.models)])
                print(f"The models' references against the first one's (the trip's own conditioning), from - to: "
                      f"peak draft {pct(c[:, 0].min())} - {pct(c[:, 0].max())}, peak buff {pct(c[:, 1].min())} - "
                      f"{pct(c[:, 1].max())}, worst envelope {pct(c[:, 2].min())} - {pct(c[:, 2].max())}, rms of the "
                      f"envelopes {pct(c[:, 4].min())} - {pct(c[:, 4].max())}.")
            print("Errors at or below the floor are within what the trip itself can tell apart. Where the run as set\n"
                  "moves as far under that change as its error against the reference, its error is largely the\n"
                  "trip's sensitivity at that tolerance (a draw). --spread K shows the band such runs fall in; a\n"
                  "band whose median misses the reference shows a bias as well.")
        else:
            print("No floor: the scenario has no wagon type whose mass could be perturbed.")
        if a.keep:
            shutil.copytree(tmp, a.keep)
            print(f"trip files kept in {a.keep}")
    except Failure as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
