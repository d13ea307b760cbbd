#!/usr/bin/python3
"""What the solver's tolerances do to a sweep's results, run by run.

Runs a study (haulsim sweep) at each tolerance setting asked for and at a reference
setting, over DRAWS draws of the model: draw k sets one value (--draw, by default the
C80 wagons' mass, 100 t) 1e-5 k higher, which moves the trips as little as a
rounding does. Every run of a setting is compared with the same run of the
reference of its draw. For each output of the study it prints, per setting:

  - the run-by-run error |x - x_ref| / |x_ref|: its median, 90th percentile and
    largest value over all runs and draws, and the share of runs off by more than
    5 % and 10 %;
  - the error of the sweep's statistics over its runs (the median, the 95th
    percentile and the largest value), the worst draw.

The floor line gives the same run-by-run measure for the references' own draws
against their draw 0: how far a run moves for a change far below any tolerance.
Where a setting's tails are no wider than the floor's, the tolerance is not what
decides them.

Usage: sweep_accuracy.py BUILD_DIR STUDY.toml [--settings F:R,F:R,...] [--reference F:R]
                         [--draws K] [--draw PATH=VALUE] [--threads N] [--keep DIR]
(F: solver.force_tolerance_kN, R: solver.tolerance_mps; defaults 4:4e-4,1:1e-4 against
0.0625:6.25e-6, 4 draws.)
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib

import h5py
import numpy as np

DRAW_STEP = 1e-5


def parse_settings(text, what):
    try:
        out = [(float(f), float(r)) for f, r in (p.split(":") for p in text.split(","))]
    except ValueError:
        sys.exit(f"sweep_accuracy: {what} {text!r}: expected pairs F:R such as 4:4e-4,1:1e-4")
    if any(f <= 0 or r <= 0 for f, r in out):
        sys.exit(f"sweep_accuracy: {what} {text!r}: every tolerance must be positive")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build")
    ap.add_argument("study")
    ap.add_argument("--settings", default="4:4e-4,1:1e-4", help="F:R pairs (force kN : tolerance_mps)")
    ap.add_argument("--reference", default="0.0625:6.25e-6", help="the reference's F:R")
    ap.add_argument("--draws", type=int, default=4)
    ap.add_argument("--draw", default="vehicle_types.C80.mass_t=100",
                    help="PATH=VALUE: the value draw k sets to VALUE (1 + 1e-5 k)")
    ap.add_argument("--threads", type=int, default=0, help="threads of each sweep (0: all cores)")
    ap.add_argument("--keep", metavar="DIR", help="keep the sweep files in DIR (a new directory)")
    a = ap.parse_args()
    settings = parse_settings(a.settings, "--settings")
    (reference,) = parse_settings(a.reference, "--reference")
    if a.draws < 2:
        sys.exit("sweep_accuracy: --draws must be at least 2 (the floor compares the references' draws)")
    path, _, value = a.draw.partition("=")
    try:
        nominal = float(value)
    except ValueError:
        sys.exit(f"sweep_accuracy: --draw {a.draw!r}: expected PATH=VALUE with a number")
    hs = os.path.join(a.build, "haulsim")
    if not os.path.isfile(hs):
        sys.exit(f"sweep_accuracy: {hs}: no such file (build first: scripts/setup.sh)")
    try:
        with open(a.study, "rb") as f:
            study = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"sweep_accuracy: {a.study}: {e}")
    base_set = list(study.get("set", []))
    outputs = list(study.get("outputs", []))
    if a.keep:
        if os.path.exists(a.keep):
            sys.exit(f"sweep_accuracy: --keep {a.keep}: already exists (allowed: a new directory)")
        os.makedirs(a.keep)
    tmp = tempfile.mkdtemp(prefix="haulsim_sweep_accuracy.")

    def sweep(setting, k):
        f, r = setting
        out = os.path.join(a.keep or tmp, f"s_{f:g}_{r:g}_{k}.h5")
        sets = base_set + [f"solver.force_tolerance_kN={f!r}", f"solver.tolerance_mps={r!r}"]
        if k:
            sets.append(f"{path}={nominal * (1.0 + DRAW_STEP * k)!r}")
        toml_list = "[" + ", ".join('"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"' for s in sets) + "]"
        cmd = [hs, "sweep", a.study, "-o", out, "-q", "--overwrite", "--set", f"set={toml_list}"]
        if a.threads:
            cmd += ["--threads", str(a.threads)]
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode not in (0, 3):
            sys.exit(f"sweep_accuracy: {' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
        with h5py.File(out, "r") as h:
            status = h["runs/status"][:]
            res = {o: np.where(status == 1, h["results"][o][:], np.nan) for o in outputs}
        return res

    print(f"sweep_accuracy: {a.study}, {a.draws} draws ({path} 1e-5 k higher), reference "
          f"{reference[0]:g} kN / {reference[1]:g} m/s ...", file=sys.stderr)
    refs = [sweep(reference, k) for k in range(a.draws)]
    runs = {s: [sweep(s, k) for k in range(a.draws)] for s in settings}

    def rel(x, r):
        e = np.abs(x - r) / np.abs(r)
        return e[np.isfinite(e)]

    print(f"\n{a.study}: each run against the same run of its draw's reference ({reference[0]:g} kN, "
          f"{reference[1]:g} m/s); {a.draws} draws of {len(refs[0][outputs[0]])} runs\n")
    hdr = (f"{'output':22s} {'force kN':>9s} {'tol m/s':>8s} | {'median':>7s} {'p90':>7s} {'max':>7s} "
           f"{'> 5 %':>6s} {'> 10 %':>6s} | {'stat p50':>8s} {'stat p95':>8s} {'stat max':>8s}")
    print(hdr)
    print("-" * len(hdr))
    for o in outputs:
        rows = [(f"{f:9g} {r:8g}", [rel(runs[(f, r)][k][o], refs[k][o]) for k in range(a.draws)],
                 [runs[(f, r)][k][o] for k in range(a.draws)]) for f, r in settings]
        rows.append((f"{'floor: the references':>18s}", [rel(refs[k][o], refs[0][o]) for k in range(1, a.draws)], None))
        for label, errs, values in rows:
            e = np.concatenate(errs)
            line = (f"{o:22s} {label} | {100 * np.median(e):6.2f}% {100 * np.percentile(e, 90):6.2f}% "
                    f"{100 * e.max():6.1f}% {100 * np.mean(e > 0.05):5.1f}% {100 * np.mean(e > 0.10):5.1f}%")
            if values is not None:
                stat = []
                for fn in (np.nanmedian, lambda x: np.nanpercentile(x, 95), np.nanmax):
                    stat.append(max(abs(fn(v) / fn(refs[k][o]) - 1.0) for k, v in enumerate(values)))
                line += " | " + " ".join(f"{100 * s:7.2f}%" for s in stat)
            print(line)
    if not a.keep:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
