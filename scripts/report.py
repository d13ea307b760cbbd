#!/usr/bin/python3
"""A report of any haulsim HDF5 file: one self-contained HTML page with PNG figures and
tables.

Usage:
    report.py FILE.h5 -o DIR/

Writes DIR/index.html and the PNG figures it shows, DIR/<name>.png (relative links; the
page uses no network resource, so DIR can be copied or archived as it is). The kind of
file is recognised from its contents:

  trip         (`haulsim run -o TRIP.h5`): the summary table; speed, speed limit and
               handles against distance; coupler-force envelopes and the force map;
               vehicle accelerations; brake-cylinder pressures and brake delays; the
               energy ledger as a table and bars; for two-vehicle impacts the
               force-deflection loop;
  sweep        (`haulsim sweep STUDY.toml -o SWEEP.h5`): the study (design, parameters,
               limits, the study file), the statistics tables of `haulsim stats` as
               stored in /statistics and /sensitivity (in their units; quantiles the
               sample cannot support are shown as "-"), exceedance of the limits with
               Wilson intervals, sensitivity charts (correlations, SRC, Sobol or Morris),
               per-layout comparisons with the Kruskal-Wallis test, and the kept
               histories of the worst runs;
  calibration  (`haulsim calibrate CALIB.toml -o FIT.h5`): the fit (cost, starts,
               notes), the parameters with standard errors and bounds, the fitted
               against measured channels, and the residuals.

Exits 0 and prints the files written; 2 if the file is missing, not HDF5 or not a
haulsim file (the message names the file and what is missing); 4 if DIR cannot be
written.

Dependencies: h5py, numpy, matplotlib (Debian python3-h5py, python3-numpy,
python3-matplotlib); the figures are drawn by plot_trip.py, plot_sweep.py and
plot_calibration.py beside this script (imported as modules) and by the functions
below.
"""

import argparse
import html
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import plot_calibration  # noqa: E402
import plot_sweep  # noqa: E402
import plot_trip  # noqa: E402

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

PROG = "report.py"
G = 9.80665
DPI = 110
# how many kept histories of the worst runs a sweep report shows
WORST_SHOWN = 3


class InputError(Exception):
    pass


class OutputError(Exception):
    pass


to_str = plot_sweep.to_str
to_str_list = plot_sweep.to_str_list


# --- the numbers in the tables -----------------------------------------------------------
def decimals_for_spread(spread, magnitude):
    """As haulsim stats (src/sweep/statistics.cc): the decimals that give `spread` three
    significant digits, at most 17 significant digits in all; None if spread <= 0."""
    if not (spread > 0) or not math.isfinite(spread):
        return None
    d = max(0, 2 - math.floor(math.log10(spread)))
    m = math.floor(math.log10(magnitude)) + 1 if magnitude > 0 and math.isfinite(magnitude) else 1
    if m + d > 17:
        d = max(0, 17 - m)
    return d


def fmt(v, decimals=None, missing="-"):
    if v is None:
        return missing
    v = float(v)
    if math.isnan(v):
        return missing
    if decimals is None:
        return f"{v:.6g}"
    return f"{v:.{decimals}f}"


def fmt_sig(v, digits=3):
    if v is None or not math.isfinite(float(v)):
        return "-"
    return f"{float(v):.{digits}g}"


class Page:
    """The HTML page being built: sections of headings, paragraphs, tables, figures."""

    def __init__(self, out_dir, title):
        self.out_dir = out_dir
        self.title = title
        self.parts = []
        self.figures = []  # file names, relative to out_dir
        self.toc = []

    def h2(self, text):
        anchor = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
        self.toc.append((anchor, text))
        self.parts.append(f'<h2 id="{anchor}">{html.escape(text)}</h2>')

    def h3(self, text):
        self.parts.append(f"<h3>{html.escape(text)}</h3>")

    def p(self, text, cls=None):
        c = f' class="{cls}"' if cls else ""
        self.parts.append(f"<p{c}>{html.escape(text)}</p>")

    def pre(self, text, summary=None):
        body = f"<pre>{html.escape(text)}</pre>"
        if summary:
            body = f"<details><summary>{html.escape(summary)}</summary>{body}</details>"
        self.parts.append(body)

    def table(self, header, rows, caption=None, numeric_from=1):
        out = ['<div class="wide"><table>']
        if caption:
            out.append(f"<caption>{html.escape(caption)}</caption>")
        if any(str(h) for h in header):  # key-value tables have no header row
            out.append("<thead><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr></thead>")
        out.append("<tbody>")
        for r in rows:
            cells = []
            for k, c in enumerate(r):
                cls = ' class="num"' if k >= numeric_from and _looks_numeric(str(c)) else ""
                cells.append(f"<td{cls}>{html.escape(str(c))}</td>")
            out.append("<tr>" + "".join(cells) + "</tr>")
        out.append("</tbody></table></div>")
        self.parts.append("\n".join(out))

    def figure(self, draw, name, caption, *args):
        """draw(*args, path, written) writes one PNG; it is shown with the caption."""
        path = os.path.join(self.out_dir, name)
        written = []
        draw(*args, path, written)
        if not written:
            return
        self.figures.append(name)
        self.parts.append(f'<figure><img src="{html.escape(name)}" alt="{html.escape(caption)}">'
                          f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def write(self, subtitle):
        toc = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in self.toc)
        page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{html.escape(self.title)}</title>
<style>
body {{ font-family: sans-serif; max-width: 1300px; margin: 1.5em auto; padding: 0 1em; color: #222; }}
h1 {{ font-size: 1.6em; margin-bottom: 0.2em; }}
h2 {{ border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.8em; }}
.sub {{ color: #555; margin-top: 0; }}
.wide {{ overflow-x: auto; }}
table {{ border-collapse: collapse; margin: 0.8em 0 1.2em 0; font-size: 0.9em; }}
caption {{ text-align: left; font-weight: bold; padding-bottom: 0.3em; }}
th, td {{ border: 1px solid #ccc; padding: 0.2em 0.6em; }}
th {{ background: #f0f0f0; }}
td.num {{ text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }}
figure {{ margin: 1em 0 2em 0; }}
figure img {{ max-width: 100%; height: auto; border: 1px solid #ddd; }}
figcaption {{ color: #444; font-size: 0.9em; margin-top: 0.3em; }}
pre {{ background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }}
.note {{ color: #7a4b00; }}
</style>
</head>
<body>
<h1>{html.escape(self.title)}</h1>
<p class="sub">{html.escape(subtitle)}</p>
<nav><ul>{toc}</ul></nav>
{chr(10).join(self.parts)}
</body>
</html>
"""
        path = os.path.join(self.out_dir, "index.html")
        with open(path, "w", encoding="utf-8") as f:
            f.write(page)
        return path


def _looks_numeric(s):
    if s in ("-", "nan"):
        return True
    try:
        float(s.replace("\u00b1", " ").split()[0])
        return True
    except (ValueError, IndexError):
        return False


def save(fig, path, written):
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    written.append(path)


# --- trips ---------------------------------------------------------------------------------
SUMMARY_UNITS = {  # stored unit -> (shown unit, factor applied to the stored value)
    "N": ("kN", 1e-3), "m/s": ("km/h", 3.6), "m/s^2": ("g", 1 / G), "Pa": ("kPa", 1e-3),
    "J": ("kWh", 1 / 3.6e6), "m": ("m", 1.0), "s": ("s", 1.0),
}


def read_optional(g, name):
    name = name.lstrip("/")
    if name in g and isinstance(g[name], h5py.Dataset):
        return np.asarray(g[name][()], dtype=float)
    return None


def summary_rows(g):
    rows = []
    if "summary" not in g:
        return rows
    for key, ds in g["summary"].items():
        if not isinstance(ds, h5py.Dataset):
            continue
        v = float(np.asarray(ds[()]).ravel()[0])
        u = to_str(ds.attrs["units"]) if "units" in ds.attrs else "1"
        shown, k = SUMMARY_UNITS.get(u, (u, 1.0))
        val = v * k
        text = f"{val:.0f}" if u == "1" else (f"{val:.4g}" if abs(val) < 1e4 else f"{val:.0f}")
        rows.append((key.replace("_", " "), text, shown if shown != "1" else ""))
    return rows


def energy_rows(g):
    rows = []
    e = {}
    for name, label in plot_trip.ENERGY_COMPONENTS:
        v = read_optional(g, "energy/" + name)
        if v is not None:
            e[name] = (label, float(v.ravel()[0]))
    trac = e.get("traction", (None, 0.0))[1]
    for name, (label, v) in e.items():
        share = f"{100 * v / trac:.2f}" if trac else "-"
        rows.append((label, f"{v / 3.6e6:.3f}", f"{v / 1e6:.2f}", share))
    return rows


def pick_vehicles(n, k=5):
    """Up to k vehicle indices spread over the train, lead and tail included."""
    return sorted(set(int(round(x)) for x in np.linspace(0, n - 1, min(k, n))))


LONG_TRIP_S = 600.0  # longer trips are drawn against the lead's position, not time


def trip_axis(trip):
    """(x values, label) for histories: time for short trips, the lead front position
    for whole trips (as the speed figure)."""
    t = trip.time_s
    if t.size and t[-1] - t[0] > LONG_TRIP_S:
        return trip.lead_front_km, "lead front position (km)"
    return t, "time (s)"


def plot_accelerations(trip, g, path, written):
    t = trip.time_s
    a = read_optional(g, "history/acceleration")
    env = read_optional(g, "envelopes/vehicle_max_abs_acceleration")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 8))
    if env is not None:
        ax1.bar(np.arange(env.size), env / G, color="tab:orange", width=1.0)
        ax1.set_xlabel("vehicle (0 = lead)")
        ax1.set_ylabel("largest |acceleration| (g)")
        ax1.grid(True, alpha=0.3)
        ax1.set_title(trip.title("Largest |acceleration| of each vehicle"), fontsize=10)
    else:
        ax1.set_axis_off()
    if a is not None and a.ndim == 2 and a.shape[0] == t.size:
        x, xlabel = trip_axis(trip)
        for v in pick_vehicles(a.shape[1]):
            ax2.plot(x, a[:, v] / G, lw=0.9, label=f"vehicle {v}")
        ax2.set_xlabel(xlabel)
        ax2.set_ylabel("acceleration (g)")
        ax2.grid(True, alpha=0.3)
        ax2.legend(loc="best", fontsize=8, ncol=3)
        ax2.set_title("Acceleration of vehicles along the train", fontsize=10)
    else:
        ax2.text(0.5, 0.5, "no /history/acceleration in the file", ha="center", va="center", transform=ax2.transAxes)
        ax2.set_axis_off()
    fig.tight_layout()
    save(fig, path, written)


def plot_brakes(trip, g, path, written):
    t = trip.time_s
    p = read_optional(g, "history/brake_cylinder_pressure")
    delay = read_optional(g, "air_brake/delay")
    pos = read_optional(g, "air_brake/pipe_position")
    first = read_optional(g, "summary/first_brake_time")
    if p is None and delay is None:
        return
    have_p = p is not None and p.ndim == 2 and p.shape[0] == t.size
    x, xlabel = trip_axis(trip)
    # a whole trip: the trip, and a close-up of the first application along the train
    zoom = have_p and x is not t and first is not None and float(first.ravel()[0]) >= 0
    rows = 3 if zoom else 2
    fig, axes = plt.subplots(rows, 1, figsize=(11, 4 * rows))
    ax1, ax2 = axes[0], axes[-1]
    if have_p:
        vs = pick_vehicles(p.shape[1])
        for v in vs:
            ax1.plot(x, p[:, v] / 1e3, lw=1.0, label=f"vehicle {v}")
        ax1.set_xlabel(xlabel)
        ax1.set_ylabel("brake-cylinder pressure (kPa)")
        ax1.grid(True, alpha=0.3)
        ax1.legend(loc="best", fontsize=8, ncol=3)
        ax1.set_title(trip.title("Brake-cylinder pressure along the train"), fontsize=10)
        if zoom:
            t0 = float(first.ravel()[0])
            w = (t >= t0 - 5.0) & (t <= t0 + 90.0)
            for v in vs:
                axes[1].plot(t[w] - t0, p[w, v] / 1e3, lw=1.2, label=f"vehicle {v}")
            axes[1].set_xlabel("time since the first brake application (s)")
            axes[1].set_ylabel("brake-cylinder pressure (kPa)")
            axes[1].grid(True, alpha=0.3)
            axes[1].legend(loc="best", fontsize=8, ncol=3)
            axes[1].set_title(f"The first application (t = {t0:.0f} s)", fontsize=10)
    else:
        ax1.set_axis_off()
    if delay is not None:
        xd = pos if pos is not None and pos.shape == delay.shape else np.arange(delay.size)
        ax2.plot(xd, delay, marker=".", ms=3, lw=0.8, color="tab:red")
        ax2.set_xlabel("distance from the lead's front along the brake pipe (m)" if xd is pos else "vehicle (0 = lead)")
        ax2.set_ylabel("brake signal delay (s)")
        ax2.grid(True, alpha=0.3)
        ax2.set_title("Brake signal delay of each vehicle, Eq. (3)", fontsize=10)
    else:
        ax2.set_axis_off()
    fig.tight_layout()
    save(fig, path, written)


def trip_section(page, path, g, prefix, title_note=""):
    """The figures of one trip (a file, or a kept history in a sweep file)."""
    trip = plot_trip.Trip(path, group=g) if g is not None else plot_trip.Trip(path)
    src = g if g is not None else None
    with (h5py.File(path, "r") if src is None else _Nop(src)) as f:
        rows = summary_rows(f)
        if rows:
            page.table(["summary", "value", "units"], rows, caption="Summary" + title_note)
        page.figure(plot_trip.plot_speed, f"{prefix}speed.png",
                    "Lead speed and speed limit (km/h) against the lead front position (km); traction and "
                    "dynamic-brake handles below." + title_note, trip)
        page.figure(plot_trip.plot_forces, f"{prefix}forces.png",
                    "Coupler-force envelopes of every connection (largest draft, largest buff, kN) and the force "
                    "of every connection over time." + title_note, trip)
        page.figure(plot_accelerations, f"{prefix}accelerations.png",
                    "Largest |acceleration| of each vehicle, and the acceleration of vehicles along the train "
                    "(g) against time, or for a whole trip against the lead's position." + title_note, trip, f)
        page.figure(plot_brakes, f"{prefix}brakes.png",
                    "Brake-cylinder pressures of vehicles along the train (kPa; for a whole trip against the "
                    "lead's position, with a close-up of the first application) and each vehicle's brake "
                    "signal delay (s)." + title_note, trip, f)
        er = energy_rows(f)
        if er:
            page.table(["energy", "kWh", "MJ", "% of traction"], er, caption="Energy ledger" + title_note)
        page.figure(plot_trip.plot_energy, f"{prefix}energy.png", "The energy ledger (kWh)." + title_note, trip)
        if trip.n_vehicles == 2:
            page.figure(plot_trip.plot_force_deflection, f"{prefix}force_deflection.png",
                        "Coupler force against deflection of the connection (hysteresis loop)." + title_note, trip)
        # the set after Figs. 7-11 of Wu, Luo & Cole (2014)
        page.figure(plot_trip.plot_fig7, f"{prefix}fig7_route_controls.png",
                    "Fig. 7: track elevation (m), curvature (1/km) and the controls (handles; brake-pipe "
                    "reduction, kPa) against the lead front position (km)." + title_note, trip)
        page.figure(plot_trip.plot_fig8a, f"{prefix}fig8a_speed.png",
                    "Fig. 8 (a): lead speed against the limit and the driver's target (km/h), with the mean grade "
                    "under the train (per mille) and the air-brake applications shaded." + title_note, trip)
        page.figure(plot_trip.plot_fig8b, f"{prefix}fig8b_coupler_forces.png",
                    "Fig. 8 (b): coupler-force envelope per connection (kN) with the locomotives marked, and the "
                    "largest draft and buff force in the train against distance." + title_note, trip)
        page.figure(plot_trip.plot_fig8c, f"{prefix}fig8c_accelerations.png",
                    "Fig. 8 (c): largest |acceleration| per vehicle (m/s\u00b2) with the locomotives marked, and "
                    "the extremes in the train against distance." + title_note, trip)
        if trip.loco_vehicle is not None and trip.loco_vehicle.size > 0:
            page.figure(plot_trip.plot_fig9, f"{prefix}fig9_locomotives.png",
                        "Fig. 9: each locomotive's tractive and dynamic-brake force (kN) against its speed (km/h), "
                        "over its full-handle curve." + title_note, trip)
        if trip.energy_history_J is not None:
            page.figure(plot_trip.plot_fig10, f"{prefix}fig10_energy_history.png",
                        "Fig. 10: the energy ledger so far (kWh) against distance." + title_note, trip)
        page.figure(plot_trip.plot_fig11, f"{prefix}fig11_energy_composition.png",
                    "Fig. 11: the composition of the traction energy (%)." + title_note, trip)
        if trip.solver_steps is not None and trip.time_s.size >= 2:
            page.figure(plot_trip.plot_solver, f"{prefix}solver.png",
                        "Where the solver worked: accepted steps per simulated second, over the largest draft and "
                        "buff force in the train. Slack run-ins and draft-buff transitions take hundreds of steps "
                        "a second; a steady train a few." + title_note, trip)


class _Nop:
    def __init__(self, g):
        self.g = g

    def __enter__(self):
        return self.g

    def __exit__(self, *a):
        return False


def report_trip(path, out_dir):
    with h5py.File(path, "r") as f:
        scenario = to_str(f.attrs["scenario_path"]) if "scenario_path" in f.attrs else "?"
        status = to_str(f.attrs["trip_status"]) if "trip_status" in f.attrs else "?"
        version = to_str(f.attrs["haulsim_version"]) if "haulsim_version" in f.attrs else "?"
        n = f["train/mass"].shape[0] if "train/mass" in f else "?"
        resolved = to_str(f.attrs["scenario_resolved_toml"]) if "scenario_resolved_toml" in f.attrs else ""
    page = Page(out_dir, f"Trip report: {os.path.basename(path)}")
    page.h2("Trip")
    page.table(["", ""], [("file", path), ("scenario", scenario), ("status", status), ("vehicles", n),
                          ("haulsim", version)], numeric_from=9)
    if resolved:
        page.pre(resolved, summary="the resolved scenario (every value in force)")
    trip_section(page, path, None, "")
    return page, f"{path}: trip of {n} vehicles, {status}"


# --- sweeps -------------------------------------------------------------------------------
def stats_units(ds, fallback_units):
    """The unit of a /statistics dataset and the factor to its value as shown: files of
    this version store display units; older ones stored the /results units."""
    u = to_str(ds.attrs["units"]) if "units" in ds.attrs else "1"
    if u.startswith("(as"):
        du, k = plot_sweep.display(fallback_units)
        return du, k
    return u, 1.0


def sweep_tables(page, f, sw):
    if "statistics" not in f:
        page.p("This file has no /statistics: run `haulsim stats --write FILE` to store them; the tables are "
               "left out.", cls="note")
        return
    # statistics per output
    levels = ["p1", "p5", "p25", "p50", "p75", "p95", "p99"]
    rows = []
    for o in sw.outputs:
        g = f"statistics/{o.name}"
        if g not in f:
            continue
        du, k = stats_units(f[g + "/mean"], o.stored_units)
        val = {key: float(np.asarray(f[g + "/" + key][()]).ravel()[0]) * k for key in ("mean", "std", "min", "max")}
        n = int(np.asarray(f[g + "/n"][()]).ravel()[0]) if g + "/n" in f else o.values.size
        q = np.asarray(f[g + "/quantiles"][()], dtype=float).ravel() * k
        spread = val["std"] if val["std"] > 0 else val["max"] - val["min"]
        d = decimals_for_spread(spread, max(abs(val["min"]), abs(val["max"])))
        # a file of an older haulsim stored every quantile: apply the support rule here too
        qs = [fmt(x, d) if n * min(p, 1 - p) >= 1 - 1e-9 else "-"
              for x, p in zip(q, [0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99])]
        rows.append([o.name, du if du != "1" else "", n, fmt(val["mean"], d), fmt(val["std"], d), fmt(val["min"], d)]
                    + qs + [fmt(val["max"], d)])
    page.table(["output", "units", "n", "mean", "std", "min"] + levels + ["max"], rows,
               caption="Statistics over the done runs", numeric_from=2)
    page.p("Each row has the decimals that give its standard deviation three significant digits. A p-quantile is "
           "shown only if n min(p, 1 - p) >= 1 (p1 and p99 need n >= 100, p5 and p95 n >= 20); otherwise \"-\".")
    # exceedance
    rows = []
    for o in sw.outputs:
        g = f"statistics/{o.name}"
        if g + "/exceedance" not in f:
            continue
        p = np.asarray(f[g + "/exceedance"][()], dtype=float).ravel()
        lo = np.asarray(f[g + "/exceedance_ci_low"][()], dtype=float).ravel()
        hi = np.asarray(f[g + "/exceedance_ci_high"][()], dtype=float).ravel()
        texts = to_str_list(f[g + "/exceedance"].attrs.get("limits"))
        n = int(np.asarray(f[g + "/n"][()]).ravel()[0]) if g + "/n" in f else o.values.size
        for t, a, b, c in zip(texts, p, lo, hi):
            rows.append([t, n, int(round(a * n)), fmt(a, 4), fmt(b, 4), fmt(c, 4)])
    if rows:
        page.table(["limit", "n", "exceeding", "probability", "95 % low", "95 % high"], rows,
                   caption="Exceedance of the study limits (95 % Wilson score intervals)")


def layout_tables(page, f, sw):
    rows = []
    for o in sw.outputs:
        g = f"statistics/{o.name}/by_layout"
        if g + "/mean" not in f:
            continue
        du, k = stats_units(f[g + "/mean"], o.stored_units)
        lays = to_str_list(f[g + "/mean"].attrs.get("layouts"))
        n = np.asarray(f[g + "/n"][()], dtype=float).ravel()
        mean, std, mn, mx = (np.asarray(f[g + "/" + key][()], dtype=float).ravel() * k for key in ("mean", "std", "min", "max"))
        q = np.asarray(f[g + "/quantiles"][()], dtype=float).reshape(len(lays), 7) * k
        d = None
        for s_, a, b in zip(std, mn, mx):
            dk = decimals_for_spread(s_, max(abs(a), abs(b)))
            if dk is not None:
                d = dk if d is None else max(d, dk)
        for j, lay in enumerate(lays):
            nn = int(n[j])
            sup = lambda p: nn * min(p, 1 - p) >= 1 - 1e-9  # noqa: E731
            rows.append([o.name, du if du != "1" else "", lay, nn, fmt(mean[j], d), fmt(std[j], d), fmt(mn[j], d),
                         fmt(q[j, 1], d) if sup(0.05) else "-", fmt(q[j, 3], d) if sup(0.5) else "-",
                         fmt(q[j, 5], d) if sup(0.95) else "-", fmt(mx[j], d)])
    if rows:
        page.table(["output", "units", "layout", "n", "mean", "std", "min", "p5", "p50", "p95", "max"], rows,
                   caption="Statistics per consist layout (in the study's order)", numeric_from=3)
    # a grid of the layout against one other parameter: every run, one table per output
    other = [j for j in range(len(sw.param_names)) if j != sw.layout_col]
    if sw.method == "grid" and sw.layout_col is not None and len(other) == 1:
        j = other[0]
        levels = sorted(set(sw.values[:, j].tolist()))
        u = sw.param_units[j]
        head = [f"{sw.param_names[j]} = {x:g}{'' if u in ('1', '') else ' ' + u}" for x in levels]
        for o in sw.outputs:
            cells = {}
            for lay, x, y in zip(sw.layouts, sw.values[:, j], o.values):
                cells.setdefault((lay, x), []).append(y)
            allv = np.asarray(o.values, dtype=float)
            d = decimals_for_spread(float(np.std(allv)), float(np.max(np.abs(allv))) if allv.size else 0.0)
            d = None if d is None else max(0, d - 1)
            rows = [[lay] + [fmt(np.mean(cells[(lay, x)]), d) if (lay, x) in cells else "-" for x in levels]
                    for lay in sw.layout_order]
            page.table(["layout"] + head, rows, caption=f"{o.name} ({o.units}) per layout and {sw.param_names[j]} "
                       "(the grid; the mean if a cell has several runs)")
    if "sensitivity/categorical/kruskal_wallis_H" in f:
        H = f["sensitivity/categorical/kruskal_wallis_H"]
        names = to_str_list(H.attrs.get("rows"))
        h = np.asarray(H[()], dtype=float).ravel()
        df = np.asarray(f["sensitivity/categorical/df"][()], dtype=float).ravel()
        p = np.asarray(f["sensitivity/categorical/p_value"][()], dtype=float).ravel()
        e = np.asarray(f["sensitivity/categorical/eta_squared"][()], dtype=float).ravel()
        rows = [[nm, fmt(h[i], 2), f"{df[i]:.0f}", fmt_sig(p[i]), fmt(e[i], 3)] for i, nm in enumerate(names)]
        page.table(["output", "Kruskal-Wallis H", "df", "p", "eta\u00b2"], rows,
                   caption="Do the layouts differ? Kruskal-Wallis test and the correlation ratio eta\u00b2 "
                           "(the share of the output's variance between layouts)")


def sensitivity_tables(page, f, sw):
    if "sensitivity/correlation/spearman" in f:
        cols = to_str_list(f["sensitivity/correlation/spearman"].attrs.get("columns"))
        rws = to_str_list(f["sensitivity/correlation/spearman"].attrs.get("rows"))
        cat = set(to_str_list(f["sensitivity/correlation/spearman"].attrs.get("categorical")))
        if sw.layout_col is not None and sw.layout_col < len(cols):
            cat.add(cols[sw.layout_col])  # files of an older haulsim: the layout as a number
        m = {k: np.asarray(f["sensitivity/correlation/" + k][()], dtype=float).reshape(len(rws), len(cols))
             for k in ("pearson", "spearman", "src")}
        rows = []
        for i, r in enumerate(rws):
            for j, c in enumerate(cols):
                if c in cat:
                    continue
                rows.append([r, c, fmt(m["pearson"][i, j], 3), fmt(m["spearman"][i, j], 3), fmt(m["src"][i, j], 3)])
        page.table(["output", "parameter", "Pearson", "Spearman", "SRC"], rows,
                   caption="Correlation of each output with each numeric parameter (the layout is a category: "
                           "see the layout tables)", numeric_from=2)
    if "sensitivity/sobol/S1" in f:
        cols = to_str_list(f["sensitivity/sobol/S1"].attrs.get("columns"))
        rws = to_str_list(f["sensitivity/sobol/S1"].attrs.get("rows"))
        m = {k: np.asarray(f["sensitivity/sobol/" + k][()], dtype=float).reshape(len(rws), len(cols))
             for k in ("S1", "S1_conf", "ST", "ST_conf")}
        rows = [[r, c, f"{fmt(m['S1'][i, j], 3)} \u00b1 {fmt(m['S1_conf'][i, j], 3)}",
                 f"{fmt(m['ST'][i, j], 3)} \u00b1 {fmt(m['ST_conf'][i, j], 3)}"]
                for i, r in enumerate(rws) for j, c in enumerate(cols)]
        page.table(["output", "parameter", "S1 \u00b1 95 %", "ST \u00b1 95 %"], rows,
                   caption="Sobol indices (bootstrap 95 % half-widths)", numeric_from=2)
    if "sensitivity/morris/mu_star" in f:
        ds = f["sensitivity/morris/mu_star"]
        cols = to_str_list(ds.attrs.get("columns"))
        rws = to_str_list(ds.attrs.get("rows"))
        ru = to_str_list(ds.attrs.get("row_units"))
        mu = np.asarray(ds[()], dtype=float).reshape(len(rws), len(cols))
        sg = np.asarray(f["sensitivity/morris/sigma"][()], dtype=float).reshape(len(rws), len(cols))
        rows = []
        for i, r in enumerate(rws):
            if len(ru) == len(rws):
                u, k = ru[i], 1.0
            else:
                o = sw.output(r)
                u, k = (o.units, o.factor) if o is not None else ("1", 1.0)
            for j, c in enumerate(cols):
                rows.append([r, u, c, fmt_sig(mu[i, j] * k, 4), fmt_sig(sg[i, j] * k, 4)])
        page.table(["output", "units per parameter range", "parameter", "mu*", "sigma"], rows,
                   caption="Morris elementary effects", numeric_from=3)


def plot_correlation(sw, f, path, written):
    """Spearman correlation and SRC of each output with each numeric parameter."""
    if "sensitivity/correlation/spearman" not in f:
        return
    ds = f["sensitivity/correlation/spearman"]
    cols = to_str_list(ds.attrs.get("columns"))
    rws = sw.output_order(to_str_list(ds.attrs.get("rows")))
    all_rows = to_str_list(ds.attrs.get("rows"))
    cat = set(to_str_list(ds.attrs.get("categorical")))
    if sw.layout_col is not None and sw.layout_col < len(cols):
        cat.add(cols[sw.layout_col])
    keep = [j for j, c in enumerate(cols) if c not in cat]
    if not keep:
        return
    sp = np.asarray(ds[()], dtype=float).reshape(len(all_rows), len(cols))
    src = np.asarray(f["sensitivity/correlation/src"][()], dtype=float).reshape(len(all_rows), len(cols))
    n_rows, n_cols = plot_sweep.grid_shape(len(rws), 3)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.2 * n_cols, 0.45 * len(keep) * n_rows + 2.2 * n_rows + 0.8),
                             squeeze=False)
    y = np.arange(len(keep))
    for ax, name in zip(axes.ravel(), rws):
        i = all_rows.index(name)
        ax.barh(y - 0.2, sp[i, keep], height=0.38, color="tab:blue", label="Spearman")
        ax.barh(y + 0.2, np.nan_to_num(src[i, keep]), height=0.38, color="tab:orange", label="SRC")
        ax.set_yticks(y)
        ax.set_yticklabels([cols[j] for j in keep], fontsize=9)
        ax.invert_yaxis()
        ax.set_xlim(-1.05, 1.05)
        ax.axvline(0, color="0.3", lw=0.8)
        ax.set_xlabel("coefficient (1)")
        ax.set_title(plot_sweep.pretty(name), fontsize=10)
        ax.grid(True, axis="x", alpha=0.3)
    plot_sweep.hide_unused(axes, len(rws))
    axes.ravel()[0].legend(loc="lower right", fontsize=8)
    fig.suptitle(f"{sw.title}: Spearman correlation and standardised regression coefficients "
                 f"({sw.n_done} done runs)", fontsize=10)
    fig.tight_layout()
    save(fig, path, written)


def study_rows(text):
    if tomllib is None or not text:
        return None, []
    try:
        st = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return None, []
    rows = []
    for p in st.get("parameter", []):
        if not isinstance(p, dict):
            continue
        if "values" in p:
            what = "one of " + ", ".join(str(v) for v in p["values"])
        else:
            d = p.get("distribution", "uniform")
            keys = [k for k in ("min", "max", "mean", "std", "mu", "sigma") if k in p]
            what = d + " (" + ", ".join(f"{k} {p[k]}" for k in keys) + ")"
        rows.append([p.get("name", p.get("path", "?")), p.get("path", "?"), p.get("per", "all"), what])
    return st, rows


def report_sweep(path, out_dir):
    try:
        sw = plot_sweep.Sweep(path)
    except plot_sweep.PlotError as e:
        raise InputError(str(e)) from None
    page = Page(out_dir, f"Sweep report: {sw.title or os.path.basename(path)}")
    with h5py.File(path, "r") as f:
        text = to_str(f.attrs["study_toml"]) if "study_toml" in f.attrs else ""
        st, prow = study_rows(text)
        page.h2("Study")
        info = [("file", path), ("study", to_str(f.attrs["study_path"]) if "study_path" in f.attrs else "?"),
                ("design", f"{sw.method}, seed {to_str(f.attrs['seed']) if 'seed' in f.attrs else '?'}"),
                ("runs", f"{sw.n_runs}: {sw.n_done} done, {sw.n_failed} failed, {sw.n_pending} pending"),
                ("haulsim", to_str(f.attrs["haulsim_version"]) if "haulsim_version" in f.attrs else "?")]
        if st:
            if st.get("description"):
                info.insert(1, ("description", st["description"]))
            info.append(("base scenario", str(st.get("scenario", "?"))))
            if st.get("set"):
                info.append(("scenario overrides", "; ".join(st["set"])))
        lims = to_str_list(f["results"].attrs.get("limits"))
        info.append(("limits", "; ".join(lims) if lims else "none"))
        page.table(["", ""], info, numeric_from=9)
        if prow:
            page.table(["parameter", "path", "per", "distribution or values (the units of the path)"], prow,
                       caption="Parameters", numeric_from=9)
        if text:
            page.pre(text, summary="the study file")
        for w in sw.limit_warnings + sw.notes:
            page.p("note: " + w, cls="note")

        page.h2("Statistics")
        sweep_tables(page, f, sw)
        page.figure(plot_sweep.plot_histograms, "histograms.png",
                    "Peak coupler forces over the done runs (kN) with the study limits.", sw)
        if any(sw.limits.values()):
            page.figure(plot_sweep.plot_exceedance, "exceedance.png",
                        "Exceedance P(output > x) of the done runs, with the limit and its 95 % Wilson interval.", sw)

        page.h2("Sensitivity")
        sensitivity_tables(page, f, sw)
        page.figure(plot_correlation, "correlation.png",
                    "Spearman correlation and SRC of each output with each numeric parameter.", sw, f)
        if sw.sobol is not None:
            page.figure(plot_sweep.plot_sobol, "sobol.png", "Sobol first-order and total indices, 95 % intervals.", sw)
        if sw.morris is not None:
            page.figure(plot_sweep.plot_morris, "morris.png", "Morris sigma against mu* per parameter.", sw)
        page.figure(plot_sweep.plot_scatter, "scatter.png",
                    "Each output against each parameter (done runs; the layout as box plots).", sw)

        if sw.layouts is not None:
            page.h2("Layouts")
            layout_tables(page, f, sw)
            page.figure(plot_sweep.plot_layouts, "layouts.png", "Each output per consist layout (done runs).", sw)

        kept = sorted((k for k in f["histories"].keys() if k.startswith("run_")), key=lambda k: int(k[4:])) \
            if "histories" in f else []
        if kept:
            page.h2("Worst runs")
            by = "max_buff_force"
            if st and isinstance(st.get("histories"), dict):
                by = st["histories"].get("worst_by", by)
            res = np.asarray(f["results/" + by][()], dtype=float) if "results/" + by in f else None
            ids = [int(k[4:]) for k in kept]
            if res is not None:
                ids.sort(key=lambda r: -res[r] if math.isfinite(res[r]) else math.inf)
            du, k = plot_sweep.display(to_str(f["results/" + by].attrs.get("units", "1"))) if res is not None else ("", 1)
            page.p(f"Kept histories ({len(ids)}: runs {', '.join(str(r) for r in sorted(ids))}); shown: the "
                   f"{min(WORST_SHOWN, len(ids))} with the largest {by}.")
            values = np.asarray(f["design/values"][()], dtype=float)
            lay = to_str_list(f["design/layout"][()]) if "design/layout" in f else None
            for r in ids[:WORST_SHOWN]:
                params = []
                for j, name in enumerate(sw.param_names):
                    if lay is not None and j == sw.layout_col:
                        params.append(f"{name} {lay[r]}")
                    else:
                        u = sw.param_units[j]
                        params.append(f"{name} {values[r, j]:.4g}{'' if u in ('1', '') else ' ' + u}")
                head = f"Run {r}"
                if res is not None:
                    head += f": {by} {res[r] * k:.4g} {du}"
                page.h3(head)
                page.p("parameters: " + "; ".join(params))
                trip_section(page, path, f[f"histories/run_{r}"], f"run{r}_", title_note=f" (run {r})")
    return page, f"{path}: {sw.n_runs} runs ({sw.method}), {sw.n_done} done"


# --- calibrations ---------------------------------------------------------------------------
def report_calibration(path, out_dir):
    try:
        fit = plot_calibration.Fit(path)
    except plot_calibration.InputError as e:
        raise InputError(str(e)) from None
    page = Page(out_dir, f"Calibration report: {fit.title or os.path.basename(path)}")
    page.h2("Fit")
    info = [("file", path), ("model", fit.model), ("loss", fit.loss), ("residual", fit.residual_kind)]
    lines = [ln for ln in fit.fit_lines()[1:] if not ln.startswith("loss ")]  # loss and residual: in the table
    page.table(["", ""], info, numeric_from=9)
    for ln in lines:
        page.p(ln, cls="note" if ln.startswith("note:") else None)
    page.h2("Parameters")
    rows = []
    for i, name in enumerate(fit.p_name):
        unit = fit.p_unit[i]
        v, se = float(fit.p_value[i]), float(fit.p_se[i])
        val = plot_calibration.format_value_se(v, se) if math.isfinite(se) and se > 0 else f"{v:.4g}"
        status = []
        if fit.p_at_bound[i] < 0:
            status.append("at lower bound")
        elif fit.p_at_bound[i] > 0:
            status.append("at upper bound")
        if fit.p_ident[i] == 0:
            status.append("not identifiable")
        lo, hi = float(fit.p_min[i]), float(fit.p_max[i])
        rel = f"{100 * se / abs(v):.2g}" if math.isfinite(se) and se > 0 and v != 0 else "-"
        rows.append([name, val, "" if unit in ("1", "") else unit, rel,
                     f"[{lo:.4g}, {hi:.4g}]" if math.isfinite(lo) and math.isfinite(hi) else "",
                     ", ".join(status) or "ok"])
    page.table(["parameter", "value \u00b1 1 standard error", "units", "std. error (%)", "bounds", "status"], rows,
               caption="Fitted parameters", numeric_from=1)
    with h5py.File(path, "r") as f:
        if "correlation" in f and isinstance(f["correlation"], h5py.Dataset):
            c = np.asarray(f["correlation"][()], dtype=float)
            if c.shape == (len(fit.p_name), len(fit.p_name)):
                page.table([""] + fit.p_name, [[n] + [fmt(x, 2) for x in c[i]] for i, n in enumerate(fit.p_name)],
                           caption="Correlation of the parameter estimates", numeric_from=1)
    rows = []
    for t in fit.tests:
        for ch in t.channels.values():
            nr = ch.nrmse_percent()
            rows.append([t.id, t.role, ch.name, plot_calibration.display(ch.unit)[1],
                         fmt_sig(nr, 3) if nr is not None else "-"])
    if rows:
        page.table(["test", "role", "channel", "units", "NRMSE (%)"], rows,
                   caption="Tests: normalised RMS error of the fitted model against the measurements", numeric_from=4)
    page.h2("Fits and residuals")
    if fit.model == "draft_gear":
        page.figure(plot_calibration.plot_loops, "loops.png",
                    "Coupler force against deflection: measured and fitted, per test.", fit)
        page.figure(plot_calibration.plot_histories, "histories.png",
                    "Measured and fitted channels against time, per test.", fit)
    elif fit.model == "air_brake":
        page.figure(plot_calibration.plot_pressures, "pressures.png",
                    "Brake-cylinder pressures: measured and fitted, per test.", fit)
    page.figure(plot_calibration.plot_residuals, "residuals.png", "Residuals of every channel against time.", fit)
    return page, f"{path}: {fit.model} calibration, {len(fit.p_name)} parameters, {len(fit.tests)} tests"


# --- main -----------------------------------------------------------------------------------
def kind_of(path):
    if not os.path.exists(path):
        raise InputError(f"file not found: {path}")
    if not os.path.isfile(path):
        raise InputError(f"not a file: {path}")
    if not h5py.is_hdf5(path):
        raise InputError(f"{path}: not an HDF5 file")
    try:
        with h5py.File(path, "r") as f:
            if to_str(f.attrs.get("kind", "")) == "calibration":
                return "calibration"
            if "runs/status" in f and "design/values" in f:
                return "sweep"
            if "history" in f or "summary" in f:
                return "trip"
    except OSError as e:
        raise InputError(f"{path}: cannot open as an HDF5 file ({e})") from None
    raise InputError(f"{path}: not a haulsim trip, sweep or calibration file (no /history or /summary, no "
                     "/runs/status with /design/values, no root attribute kind = \"calibration\")")


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description="Write an HTML report (PNG figures and tables) of a haulsim file.")
    ap.add_argument("file", help="a trip, sweep or calibration HDF5 file of haulsim")
    ap.add_argument("-o", "--output", metavar="DIR", required=True, help="directory for index.html and the figures")
    args = ap.parse_args(argv)
    try:
        kind = kind_of(args.file)
        try:
            os.makedirs(args.output, exist_ok=True)
        except OSError as e:
            raise OutputError(f"cannot create the output directory {args.output}: {e}") from None
        build = {"trip": report_trip, "sweep": report_sweep, "calibration": report_calibration}[kind]
        page, subtitle = build(args.file, args.output)
        index = page.write(subtitle)
    except (InputError, plot_trip.PlotError, plot_sweep.PlotError, plot_calibration.InputError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except (OutputError, plot_calibration.OutputError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 4
    print(f"{kind} report: {index}")
    for name in page.figures:
        print("  " + os.path.join(args.output, name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
