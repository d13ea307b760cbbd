#!/usr/bin/python3
"""The TDEAS case study over the route's total fall.

Usage: tdeas_fall_study.py [--scales S ...] [-o DIR] [--haulsim PATH]

Regenerates the synthetic route (scripts/make_tdeas_route.py --descent-scale S: the
long descents stretched by S, the rolling ascents grown to keep the net rise +70 m)
at each scale, runs the case-study trip on each (studies/tdeas_case/trip.toml with
route.file set), and writes into DIR (default results/tdeas_fall):
    route_s<S>.csv, trip_s<S>.h5    each route and its trip
    fall_study.csv                  total fall (m), traction (kWh) and every share (%)
    fall_study.png                  the shares against the total fall, with the paper's
and prints the table. The x axis is the fall measured on each route, not the scale.
Runs with /usr/bin/python3 and Debian's python3-h5py, numpy and matplotlib.
"""
import argparse
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# (term, label, the paper's share in % of traction: Wu, Luo & Cole 2014, Sec. 5)
TERMS = [("dynamic_brake", "dynamic brake", 40.0), ("propulsion_resistance", "propulsion resistance", 42.48),
         ("gravitational", "gravitational", 12.0), ("curving_resistance", "curving resistance", 5.0),
         ("air_brake", "air brake", 0.5)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scales", type=float, nargs="+", default=[0.75, 1.0, 1.25, 1.5, 1.75, 2.0])
    ap.add_argument("-o", "--output", default=os.path.join(ROOT, "results", "tdeas_fall"))
    ap.add_argument("--haulsim", default=os.path.join(ROOT, "build", "haulsim"))
    a = ap.parse_args(argv)
    os.makedirs(a.output, exist_ok=True)
    rows = []
    for s in a.scales:
        route = os.path.join(a.output, f"route_s{s:g}.csv")
        trip = os.path.join(a.output, f"trip_s{s:g}.h5")
        g = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "make_tdeas_route.py"),
                            "--descent-scale", f"{s:g}", "--output", route], capture_output=True, text=True)
        if g.returncode:
            print(f"scale {s:g}: no route ({g.stderr.strip().splitlines()[-1]}); skipped", file=sys.stderr)
            continue
        r = subprocess.run([a.haulsim, "run", os.path.join(ROOT, "studies", "tdeas_case", "trip.toml"),
                            "--set", f'route.file="{route}"', "-o", trip, "-q"], capture_output=True, text=True)
        if r.returncode:
            sys.exit(f"tdeas_fall_study.py: the trip on {route} failed:\n{r.stderr}")
        with h5py.File(trip, "r") as f:
            z = f["route/elevation"][:]
            E = {k: float(f["energy"][k][()]) for k in f["energy"]}
            before = int(f["summary/applications_before_stop"][()])
        dz = np.diff(z)
        T = E["traction"]
        rows.append([s, float(-dz[dz < 0].sum()), T / 3.6e6] + [100.0 * E[k] / T for k, _, _ in TERMS] + [before])
    if not rows:
        sys.exit("tdeas_fall_study.py: no route could be built")
    rows.sort(key=lambda r: r[1])
    R = np.array(rows)
    header = ["scale", "total_fall_m", "traction_kWh"] + [k + "_pct" for k, _, _ in TERMS] + ["applications_before_stop"]
    csv = os.path.join(a.output, "fall_study.csv")
    with open(csv, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(f"{v:.6g}" for v in r) + "\n")
    # the dynamic-brake share against the fall: a straight line through the points, and
    # the fall at which it would reach the paper's share
    fit = np.polyfit(R[:, 1], R[:, 3], 1)
    fall_at_paper = (TERMS[0][2] - fit[1]) / fit[0] if fit[0] > 0 else float("nan")

    fig, ax = plt.subplots(figsize=(11, 8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (key, label, paper) in enumerate(TERMS):
        ax.plot(R[:, 1], R[:, 3 + k], "o-", color=colors[k], label=f"{label} (haulsim)")
        ax.axhline(paper, color=colors[k], ls="--", lw=1.0, label=f"{label}: paper {paper:g} %")
    xs = np.array([R[0, 1], max(R[-1, 1], fall_at_paper if np.isfinite(fall_at_paper) else R[-1, 1])])
    ax.plot(xs, np.polyval(fit, xs), ":", color=colors[0], lw=1.2,
            label=f"dynamic brake, straight-line fit (40 % at {fall_at_paper:.0f} m)")
    ax.set_xlabel("total fall of the route (m); net rise +70 m throughout")
    ax.set_ylabel("share of the traction energy (%)")
    ax.set_ylim(0, 60)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize="small", ncol=3)
    ax.set_title("TDEAS case study: energy composition against the route's total fall")
    fig.tight_layout()
    png = os.path.join(a.output, "fall_study.png")
    fig.savefig(png, dpi=120)
    print("| descent scale | total fall (m) | traction (kWh) | " + " | ".join(l for _, l, _ in TERMS) +
          " | applications before the stop |")
    print("|---" * (len(TERMS) + 4) + "|")
    for r in rows:
        print(f"| {r[0]:g} | {r[1]:.0f} | {r[2]:,.0f} | " + " | ".join(f"{v:.2f} %" for v in r[3:3 + len(TERMS)]) +
              f" | {r[-1]:.0f} |")
    print("| paper | | 18,055 | " + " | ".join(f"{p:g} %" for _, _, p in TERMS) + " | 0 |")
    print(f"\ndynamic-brake share, straight-line fit: {fit[0]:.4f} %/m; the paper's 40 % at a fall of "
          f"{fall_at_paper:.0f} m")
    print(f"wrote {csv}\nwrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
