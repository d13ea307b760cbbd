#!/usr/bin/python3
"""Plot a haulsim sweep HDF5 file (written by `haulsim sweep STUDY.toml -o SWEEP.h5`).

Usage:
    plot_sweep.py SWEEP.h5 -o PREFIX

Writes
    PREFIX_histograms.png  histograms of max_buff_force and max_draft_force (kN) over the
                           done runs, with the study's limits on those outputs (the
                           /results attribute `limits`, e.g. "max_buff_force <= 2250 kN")
                           drawn as vertical lines
    PREFIX_scatter.png     a grid: every output in /results (rows) against every design
                           parameter of /design/values (columns); the consist layout
                           (if the study varies it, /design/layout) as a box plot with
                           the runs drawn as jittered points, one box per layout; in the
                           other panels the points are coloured by layout
    PREFIX_exceedance.png  for each output with a study limit: the empirical exceedance
                           curve P(output > x) of the done runs (log y), the limit as a
                           vertical line, and at the limit the exceedance probability and
                           its 95 % Wilson interval as computed by `haulsim stats`
                           (/statistics/<output>/exceedance, exceedance_ci_low, _high);
                           skipped (with a note) if no output has a limit
    PREFIX_sobol.png       (Saltelli sweeps) per output, the first-order S1 and total ST
                           Sobol indices of each parameter with their 95 % bootstrap
                           half-widths S1_conf, ST_conf (/sensitivity/sobol)
    PREFIX_morris.png      (Morris sweeps) per output, sigma against mu* of the elementary
                           effects of each parameter (/sensitivity/morris), in output
                           units per parameter range
    PREFIX_layouts.png     (studies that vary consist.layout) per output, a box plot of the
                           done runs of each layout with the runs as jittered points
and prints the list of files written. The sobol, morris and exceedance figures read what
`haulsim stats --write SWEEP.h5` stores (a sweep stores them at the end); without it the sensitivity
figures are skipped and the exceedance figure lacks the intervals (a note says so).

Only runs with /runs/status == 1 (done) are plotted; the number of failed (-1) and
pending (0) runs skipped is printed. Units are converted for reading: N -> kN,
J -> kWh, Pa -> kPa, m/s^2 -> g, m/s -> km/h (as `haulsim stats`); m and s stay. Design parameters keep the
units of the study file (the `units` attribute of /design/values, e.g. mm, kN, s).

Exits non-zero with a message if the file is missing, is not HDF5, is not a sweep file
(no /runs/status, /design/values or /results), or has no done run.
The sweep file layout is described in docs/study.md.

Dependencies: h5py, numpy, matplotlib (Debian python3-h5py, python3-numpy,
python3-matplotlib); the Agg backend is used, no display is needed.
"""

import argparse
import math
import textwrap
from collections import namedtuple
import os
import sys

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

try:  # Python 3.11+
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

PROG = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "plot_sweep.py"

HISTOGRAM_OUTPUTS = ["max_buff_force", "max_draft_force"]

# stored (SI) unit -> (display unit, factor: display = stored * factor)
DISPLAY_UNITS = {
    "N": ("kN", 1e-3),
    "J": ("kWh", 1.0 / 3.6e6),
    "Pa": ("kPa", 1e-3),
    "m/s^2": ("g", 1.0 / 9.80665),
    "m/s": ("km/h", 3.6),
}

# units a limit may be written in (as src/io/study.cc ParseLimit): factor to SI
LIMIT_UNITS = {
    "": 1.0, "N": 1.0, "kN": 1e3, "MN": 1e6, "m/s^2": 1.0, "g": 9.80665, "m": 1.0, "km": 1e3,
    "s": 1.0, "min": 60.0, "h": 3600.0, "J": 1.0, "kJ": 1e3, "MJ": 1e6, "kWh": 3.6e6,
    "m/s": 1.0, "km/h": 1 / 3.6, "Pa": 1.0, "kPa": 1e3,
}

LAYOUT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                  "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]


class PlotError(Exception):
    pass


# one output of /results over the done runs: values in display units
Output = namedtuple("Output", "name units values factor stored_units")


def to_str(value):
    """An HDF5 string attribute or element as str (h5py may give str, bytes or numpy)."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return ", ".join(to_str(v) for v in value.ravel())
        value = value.ravel()[0]
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8", errors="replace")
    return str(value)


def to_str_list(value):
    if value is None:
        return []
    arr = np.atleast_1d(np.asarray(value, dtype=object))
    return [to_str(v) for v in arr.ravel()]


def display(units):
    """(display unit, factor) for a stored unit."""
    return DISPLAY_UNITS.get(units, (units, 1.0))


def unit_label(units):
    return "" if units in ("", "1") else f" ({units})"


def parse_limit(text):
    """'max_buff_force <= 2250 kN' -> (output, bound in SI) or None if not understood."""
    parts = text.split()
    if len(parts) < 3 or parts[1] != "<=":
        return None
    try:
        value = float(parts[2])
    except ValueError:
        return None
    unit = parts[3] if len(parts) > 3 else ""
    if unit not in LIMIT_UNITS or not math.isfinite(value):
        return None
    return parts[0], value * LIMIT_UNITS[unit]


class Sweep:
    """Reads the sweep file: design, statuses, results and limits."""

    def __init__(self, path):
        self.path = path
        if not os.path.exists(path):
            raise PlotError(f"sweep file not found: {path}")
        if not os.path.isfile(path):
            raise PlotError(f"not a file: {path}")
        if not h5py.is_hdf5(path):
            raise PlotError(f"{path}: not an HDF5 file")
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            hint = ""
            if "lock" in str(e).lower():
                hint = (" (a running sweep holds it open; wait for it, or set HDF5_USE_FILE_LOCKING=FALSE "
                        "to read it anyway)")
            raise PlotError(f"{path}: cannot open as an HDF5 file ({e}){hint}") from None
        with f:
            self._read(f)

    def _dataset(self, f, name):
        if name not in f or not isinstance(f[name], h5py.Dataset):
            raise PlotError(f"{self.path}: missing dataset {name}")
        return f[name]

    def _read(self, f):
        missing = [n for n in ("/runs/status", "/design/values", "/results") if n not in f]
        if missing:
            hint = ""
            if "history" in f or "summary" in f:
                hint = "; it looks like a trip file: plot it with scripts/plot_trip.py"
            raise PlotError(f"{self.path}: not a haulsim sweep file (no {', '.join(missing)}){hint}")
        self.title = self._study_title(f)

        status = np.asarray(self._dataset(f, "/runs/status")[()]).astype(np.int64).ravel()
        n = status.shape[0]
        values = np.asarray(self._dataset(f, "/design/values")[()], dtype=float)
        if values.ndim != 2 or values.shape[0] != n:
            raise PlotError(f"{self.path}: /design/values has shape {values.shape}, expected ({n}, parameters)")
        dv = f["/design/values"]
        names = to_str_list(dv.attrs.get("names"))
        units = to_str_list(dv.attrs.get("units"))
        P = values.shape[1]
        if len(names) != P:
            names = [f"parameter {j + 1}" for j in range(P)]
        if len(units) != P:
            units = ["1"] * P
        self.method = to_str(f["/design"].attrs["method"]) if "method" in f["/design"].attrs else "?"

        self.n_runs = n
        self.n_failed = int(np.sum(status < 0))
        self.n_pending = int(np.sum(status == 0))
        done = status == 1
        self.n_done = int(np.sum(done))
        if self.n_done == 0:
            raise PlotError(f"{self.path}: no done runs to plot ({n} runs: {self.n_failed} failed, "
                            f"{self.n_pending} pending)")

        self.param_names, self.param_units = names, units
        self.values = values[done]

        # the categorical consist layout, if the study varies it
        self.layout_col = None
        self.layouts = None          # layout string of each done run
        self.layout_order = []       # layout strings in study order (by design index)
        if "/design/layout" in f:
            lay = to_str_list(self._dataset(f, "/design/layout")[()])
            if len(lay) != n:
                raise PlotError(f"{self.path}: /design/layout has {len(lay)} entries, expected {n}")
            self.layout_col = self._layout_column(f, values, lay)
            self.layouts = np.array([lay[i] for i in range(n) if done[i]], dtype=object)
            if self.layout_col is not None:
                idx = {}
                for i in range(n):
                    idx.setdefault(lay[i], values[i, self.layout_col])
                self.layout_order = sorted(set(self.layouts), key=lambda s: idx[s])
            else:
                self.layout_order = sorted(set(self.layouts))

        # results: every dataset in /results, in the study's `outputs` order if known
        self.outputs = []
        names_in_file = [k for k, obj in f["/results"].items() if isinstance(obj, h5py.Dataset)]
        order = self._study_outputs(f)
        if sorted(order) == sorted(names_in_file):
            names_in_file = order
        for name in names_in_file:
            obj = f["/results"][name]
            v = np.asarray(obj[()], dtype=float).ravel()
            if v.shape[0] != n:
                raise PlotError(f"{self.path}: /results/{name} has {v.shape[0]} entries, expected {n}")
            u = to_str(obj.attrs["units"]) if "units" in obj.attrs else "1"
            du, factor = display(u)
            self.outputs.append(Output(name, du, v[done] * factor, factor, u))
        if not self.outputs:
            raise PlotError(f"{self.path}: /results has no output datasets")

        # limits, converted to the display units of their output
        self.limits = {}
        lim_text = to_str_list(f["/results"].attrs.get("limits"))
        factors = {o.name: o.factor for o in self.outputs}
        self.limit_warnings = []
        for text in lim_text:
            if not text:
                continue
            parsed = parse_limit(text)
            if parsed is None:
                self.limit_warnings.append(f"limit \"{text}\" not understood; not drawn")
                continue
            name, bound_si = parsed
            if name in factors:
                self.limits.setdefault(name, []).append((bound_si * factors[name], text))

        # what `haulsim stats` wrote: exceedance of the limits and sensitivity indices
        self.notes = []
        self.has_statistics = "/statistics" in f
        self.exceedance = {}  # output -> {limit text: (probability, ci low, ci high, n)}
        for name in self.limits:
            g = f"/statistics/{name}"
            if g + "/exceedance" not in f:
                continue
            try:
                ds = f[g + "/exceedance"]
                p = np.asarray(ds[()], dtype=float).ravel()
                lo = np.asarray(f[g + "/exceedance_ci_low"][()], dtype=float).ravel()
                hi = np.asarray(f[g + "/exceedance_ci_high"][()], dtype=float).ravel()
                texts = to_str_list(ds.attrs.get("limits"))
                n_stat = int(np.asarray(f[g + "/n"][()]).ravel()[0]) if g + "/n" in f else None
            except (KeyError, OSError, TypeError, ValueError) as e:
                self.notes.append(f"{g}/exceedance not readable ({e}); intervals not drawn")
                continue
            if not (len(texts) == p.size == lo.size == hi.size):
                self.notes.append(f"{g}/exceedance: {p.size} entries, {lo.size} low, {hi.size} high, "
                                  f"{len(texts)} limit names; intervals not drawn")
                continue
            self.exceedance[name] = {t: (p[k], lo[k], hi[k], n_stat) for k, t in enumerate(texts)}
        self.sobol = self._matrices(f, "/sensitivity/sobol", ["S1", "ST", "S1_conf", "ST_conf"], "S1")
        self.morris = self._matrices(f, "/sensitivity/morris", ["mu_star", "sigma"], "mu_star")

    def _matrices(self, f, group, names, key):
        """The (n_outputs x P) matrices `names` of a /sensitivity group, as
        {"rows", "columns", "attrs", name: array}; None if `group/key` is absent or malformed."""
        if f"{group}/{key}" not in f:
            return None
        out = {"attrs": {k: v for k, v in f[group].attrs.items()}}
        ref = f[f"{group}/{key}"]
        out["attrs_mu"] = {k: v for k, v in ref.attrs.items()}
        out["rows"] = to_str_list(ref.attrs.get("rows"))
        out["columns"] = to_str_list(ref.attrs.get("columns"))
        for name in names:
            path = f"{group}/{name}"
            if path not in f or not isinstance(f[path], h5py.Dataset):
                out[name] = None
                continue
            m = np.asarray(f[path][()], dtype=float)
            if m.ndim == 1:
                m = m.reshape(1, -1)
            out[name] = m
        shape = out[key].shape
        if out[key].ndim != 2 or len(out["rows"]) != shape[0]:
            self.notes.append(f"{group}/{key} has shape {shape} but {len(out['rows'])} row names; not plotted")
            return None
        if len(out["columns"]) != shape[1]:
            out["columns"] = (self.param_names if len(self.param_names) == shape[1]
                              else [f"parameter {j + 1}" for j in range(shape[1])])
        for name in names:
            if out[name] is not None and out[name].shape != shape:
                self.notes.append(f"{group}/{name} has shape {out[name].shape}, expected {shape}; not drawn")
                out[name] = None
        return out

    def output_order(self, names):
        """`names` (e.g. the rows of a sensitivity matrix) in the order of self.outputs,
        then any others."""
        known = [o.name for o in self.outputs if o.name in names]
        return known + [n for n in names if n not in known]

    def output(self, name):
        for o in self.outputs:
            if o.name == name:
                return o
        return None

    @staticmethod
    def _study_outputs(f):
        text = to_str(f.attrs["study_toml"]) if "study_toml" in f.attrs else ""
        if tomllib is not None and text:
            try:
                outs = tomllib.loads(text).get("outputs", [])
                if isinstance(outs, list) and all(isinstance(o, str) for o in outs):
                    return outs
            except (tomllib.TOMLDecodeError, AttributeError):
                pass
        return []

    @staticmethod
    def _study_title(f):
        text = to_str(f.attrs["study_toml"]) if "study_toml" in f.attrs else ""
        if tomllib is not None and text:
            try:
                t = tomllib.loads(text).get("title", "")
                if t:
                    return t
            except (tomllib.TOMLDecodeError, AttributeError):
                pass
        return to_str(f.attrs["study_path"]) if "study_path" in f.attrs else ""

    def _layout_column(self, f, values, lay):
        """The /design/values column holding the layout index: the study's consist.layout
        parameter (columns follow the [[parameter]] order), else the column whose integer
        values map one-to-one onto the layout strings."""
        P = values.shape[1]
        text = to_str(f.attrs["study_toml"]) if "study_toml" in f.attrs else ""
        if tomllib is not None and text:
            try:
                params = tomllib.loads(text).get("parameter", [])
                cols = [j for j, p in enumerate(params) if isinstance(p, dict) and p.get("path") == "consist.layout"]
                if len(params) == P and cols:
                    return cols[-1]
            except (tomllib.TOMLDecodeError, AttributeError):
                pass
        for j in range(P):
            col = values[:, j]
            if not np.all(np.isfinite(col)) or not np.all(col == np.round(col)):
                continue
            pairs = set(zip(col.tolist(), lay))
            if len(pairs) == len(set(col.tolist())) == len(set(lay)):
                return j
        return None


def save(fig, path, written):
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def pretty(name):
    return name.replace("_", " ")


def plot_histograms(sw, path, written):
    outs = {o.name: (o.units, o.values) for o in sw.outputs}
    fig, axes = plt.subplots(1, len(HISTOGRAM_OUTPUTS), figsize=(12, 4.8))
    for ax, name in zip(np.atleast_1d(axes), HISTOGRAM_OUTPUTS):
        if name not in outs:
            ax.text(0.5, 0.5, f"{name}\nis not an output of this sweep", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_axis_off()
            continue
        du, v = outs[name]
        lims = sw.limits.get(name, [])
        bins = int(np.clip(np.ceil(np.sqrt(v.size)) + 2, 5, 40))
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.75, edgecolor="white", label=f"{v.size} done runs")
        for k, (bound, text) in enumerate(lims):
            above = int(np.sum(v > bound))
            ax.axvline(bound, color="tab:red", ls="--", lw=1.6,
                       label=f"limit: {text} ({above} of {v.size} above)")
        lo = min([float(np.min(v))] + [b for b, _ in lims])
        hi = max([float(np.max(v))] + [b for b, _ in lims])
        pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
        ax.set_xlim(min(0.0, lo - pad) if lo >= 0 else lo - pad, hi + pad)
        ax.set_xlabel(pretty(name) + unit_label(du))
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"{pretty(name)}: median {np.median(v):.0f}, max {np.max(v):.0f} {du}", fontsize=10)
    fig.suptitle(f"{sw.title}\n{sw.path}: {sw.n_done} done of {sw.n_runs} runs ({sw.method})", fontsize=10)
    fig.tight_layout()
    save(fig, path, written)


def plot_scatter(sw, path, written):
    outs = sw.outputs
    P = len(sw.param_names)
    n_rows, n_cols = len(outs), P
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(3.3 * n_cols + 0.6, 2.25 * n_rows + 1.2), squeeze=False)
    colour_of = {lay: LAYOUT_COLOURS[k % len(LAYOUT_COLOURS)] for k, lay in enumerate(sw.layout_order)}
    point_colours = ([colour_of[s] for s in sw.layouts] if sw.layouts is not None else "tab:blue")
    rng = np.random.default_rng(0)  # fixed jitter: the same file gives the same picture
    for r, out in enumerate(outs):
        name, du, y = out.name, out.units, out.values
        ylabel = pretty(name) + unit_label(du)
        limits = sw.limits.get(name, [])
        # an output that hardly varies (e.g. the kinetic energy change of stops from one
        # speed) is drawn as its deviation from the median, in the stored unit
        med = float(np.median(y))
        if y.size > 1 and med != 0.0 and float(np.ptp(y)) < 1e-4 * abs(med):
            y = (y - med) / out.factor
            limits = [((b - med) / out.factor, t) for b, t in limits]
            ylabel = f"{pretty(name)} \u2212 median{unit_label(out.stored_units)}\nmedian {med:.6g} {du}"
        for j in range(P):
            ax = axes[r][j]
            if j == sw.layout_col:
                groups = [y[sw.layouts == lay] for lay in sw.layout_order]
                pos = np.arange(1, len(groups) + 1)
                ax.boxplot(groups, positions=pos, widths=0.55, showfliers=False,
                           medianprops={"color": "black"}, boxprops={"color": "0.35"},
                           whiskerprops={"color": "0.35"}, capprops={"color": "0.35"})
                for k, g in enumerate(groups):
                    x = pos[k] + rng.uniform(-0.18, 0.18, g.size)
                    ax.scatter(x, g, s=9, alpha=0.7, color=colour_of[sw.layout_order[k]], zorder=3)
                ax.set_xticks(pos)
                if r == n_rows - 1:
                    ax.set_xticklabels([f"{lay}\n(n = {g.size})" for lay, g in zip(sw.layout_order, groups)],
                                       rotation=25, ha="right", fontsize=7)
                else:
                    ax.set_xticklabels([])
                ax.set_xlim(0.4, len(groups) + 0.6)
            else:
                ax.scatter(sw.values[:, j], y, s=9, alpha=0.75, c=point_colours)
                if r != n_rows - 1:
                    ax.tick_params(labelbottom=False)
            # a limit on this output, drawn where it is within reach of the data
            for bound, _ in limits:
                span = float(np.max(y) - np.min(y)) or abs(float(np.max(y))) or 1.0
                if bound <= float(np.max(y)) + 0.25 * span:
                    ax.axhline(bound, color="tab:red", ls="--", lw=1.0)
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
            ax.yaxis.get_offset_text().set_fontsize(7)
            if j == 0:
                ax.set_ylabel(ylabel, fontsize=8)
            else:
                ax.tick_params(labelleft=False)
            if r == n_rows - 1:
                label = "consist layout" if j == sw.layout_col else sw.param_names[j] + unit_label(sw.param_units[j])
                ax.set_xlabel(label, fontsize=8)
            if r == 0:
                ax.set_title(sw.param_names[j], fontsize=9)
        # share y within a row (boxplots and scatters alike)
        lo = min(a.get_ylim()[0] for a in axes[r])
        hi = max(a.get_ylim()[1] for a in axes[r])
        for a in axes[r]:
            a.set_ylim(lo, hi)
    handles = []
    if sw.layouts is not None and len(sw.layout_order) > 1:
        handles = [Line2D([], [], marker="o", ls="", color=colour_of[lay], label=lay) for lay in sw.layout_order]
    if any(sw.limits.values()):
        handles.append(Line2D([], [], color="tab:red", ls="--", label="study limit"))
    if handles:
        fig.legend(handles=handles, loc="upper right", fontsize=8, ncol=min(len(handles), 4), frameon=False)
    fig.suptitle(f"{sw.title}: outputs against design parameters\n{sw.path}: {sw.n_done} done of "
                 f"{sw.n_runs} runs ({sw.method})", fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.75 / (2.25 * n_rows + 1.2)))
    save(fig, path, written)


def grid_shape(n, max_cols):
    cols = min(n, max_cols)
    return int(math.ceil(n / cols)), cols


def hide_unused(axes, n):
    for ax in axes.ravel()[n:]:
        ax.set_axis_off()


def finish(fig, sw, what, left=False, legend_in=0.0):
    """The suptitle (`what`, the study title and the file, wrapped to the figure's
    width less `legend_in` inches kept for a figure legend at the top right),
    tight_layout, and room at the top for the suptitle and the panel titles."""
    width_in, height_in = fig.get_size_inches()
    what = f"{sw.title}: {what}" if sw.title else what[:1].upper() + what[1:]
    chars = max(36, int((width_in - (2 * legend_in if not left else legend_in)) * 12.5))
    lines = textwrap.wrap(what, chars) + textwrap.wrap(
        f"{sw.path}: {sw.n_done} done of {sw.n_runs} runs ({sw.method})", chars)
    fig.suptitle("\n".join(lines), fontsize=10, **({"x": 0.02, "ha": "left"} if left else {}))
    fig.tight_layout()
    fig.subplots_adjust(top=1.0 - (0.45 + 0.2 * len(lines)) / height_in)


def fmt_p(p):
    """A probability for a legend: 0, 1, 0.0566, 3.1e-05."""
    if not math.isfinite(p):
        return "n/a"
    if p == 0 or p == 1:
        return f"{p:.0f}"
    return f"{p:.3g}" if p >= 1e-3 else f"{p:.2e}"


def plot_exceedance(sw, path, written):
    names = [o.name for o in sw.outputs if sw.limits.get(o.name)]
    n_rows, n_cols = grid_shape(len(names), 3)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.6 * n_cols, 4.4 * n_rows + 0.9), squeeze=False)
    missing_stats = []
    for ax, name in zip(axes.ravel(), names):
        out = sw.output(name)
        v = np.sort(out.values[np.isfinite(out.values)])
        n = v.size
        lims = sw.limits[name]
        stats = sw.exceedance.get(name, {})
        if n == 0:
            ax.text(0.5, 0.5, f"{name}: no finite values", ha="center", va="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        # empirical exceedance P(X > x): 1 left of the smallest value, then after each
        # distinct value the fraction of runs above it; it is 0 from the largest value on,
        # which a log axis cannot show, so the curve drops to the bottom of the axis there
        u = np.unique(v)
        above = (n - np.searchsorted(v, u, side="right")) / n
        rows = []  # (bound, text, p, lo, hi, k, from the file?)
        for bound, text in lims:
            k = int(np.sum(v > bound))
            if text in stats:
                p, lo, hi, _ = stats[text]
                rows.append((bound, text, p, lo, hi, k, True))
            else:
                missing_stats.append(text)
                rows.append((bound, text, k / n, math.nan, math.nan, k, False))
        positive = [r[3] for r in rows if math.isfinite(r[3]) and r[3] > 0] + [r[2] for r in rows if r[2] > 0]
        floor = min([0.5 / n] + [0.5 * x for x in positive])
        floor = 10.0 ** math.floor(math.log10(floor))
        xlo = min(float(v[0]), min(b for b, _ in lims))
        xhi = max(float(v[-1]), max(b for b, _ in lims))
        pad = 0.05 * (xhi - xlo) if xhi > xlo else max(abs(xhi), 1.0) * 0.05
        x0, x1 = xlo - pad, xhi + pad
        xs = np.concatenate([[x0], u, [u[-1]]])
        ys = np.concatenate([[1.0], above, [floor]])
        ys = np.maximum(ys, floor)
        ax.step(xs[:-1], ys[:-1], where="post", color="tab:blue", lw=1.6, label=f"empirical, {n} done runs")
        ax.plot([u[-1], u[-1]], [ys[-2], floor], color="tab:blue", lw=1.6)
        for m, (bound, text, p, lo, hi, k, from_file) in enumerate(rows):
            colour = ["tab:red", "tab:purple", "tab:brown", "tab:olive"][m % 4]
            ax.axvline(bound, color=colour, ls="--", lw=1.4)
            if from_file and math.isfinite(lo) and math.isfinite(hi):
                label = (f"{text}: P = {fmt_p(p)} ({k} of {n})\n95 % Wilson CI [{fmt_p(lo)}, {fmt_p(hi)}]")
                yp = max(p, floor)
                ax.plot([bound, bound], [max(lo, floor), max(hi, floor)], color=colour, lw=3.0,
                        solid_capstyle="butt", alpha=0.85)
                for yc in (lo, hi):
                    if yc > floor:
                        ax.plot([bound], [yc], marker="_", ms=14, mew=2.2, color=colour)
                if p > 0:
                    ax.plot([bound], [yp], marker="o", ms=7, color=colour, mec="white", zorder=5, label=label)
                else:  # P = 0: the interval reaches down to the axis; mark 0 with a caret
                    ax.plot([bound], [floor], marker="v", ms=9, color=colour, clip_on=False, zorder=5,
                            label=label)
            else:
                label = f"{text}: {k} of {n} above\n(no interval: run `haulsim stats --write`)"
                ax.plot([bound], [max(k / n, floor)], marker="o" if k else "v", ms=7 if k else 9, color=colour,
                        mec="white" if k else colour, zorder=5, clip_on=False, label=label)
        ax.set_yscale("log")
        ax.set_ylim(floor, 1.5)
        ax.set_xlim(x0, x1)
        ax.set_xlabel(pretty(name) + unit_label(out.units))
        ax.set_ylabel(f"P({pretty(name)} > x)")
        ax.grid(True, which="major", alpha=0.35)
        ax.grid(True, which="minor", alpha=0.12)
        ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
        margin = ""
        if len(lims) == 1 and lims[0][0] > 0 and v[-1] >= 0:
            margin = f" ({100.0 * v[-1] / lims[0][0]:.0f} % of the limit)"
        ax.set_title(f"{pretty(name)}: largest {v[-1]:.4g} {out.units}{margin}", fontsize=10)
    hide_unused(axes, len(names))
    if missing_stats:
        why = "no /statistics: run `haulsim stats --write` on the file" if not sw.has_statistics else \
            "no entry in /statistics"
        print(f"note: exceedance interval not drawn for {', '.join(missing_stats)} ({why})")
    finish(fig, sw, "exceedance of the study limits")
    save(fig, path, written)


def dropped_note(attrs, key, one, many):
    """'; 3 base rows dropped (failed runs)' from a group attribute such as
    base_rows_dropped, or '' if it is absent or 0."""
    try:
        d = int(round(float(np.asarray(attrs.get(key, 0)).ravel()[0])))
    except (TypeError, ValueError, IndexError):
        return ""
    return f"; {d} {one if d == 1 else many} dropped (failed runs)" if d > 0 else ""


def param_ticklabels(ax, labels, pos):
    long = max((len(s) for s in labels), default=0) > 10 or len(labels) > 6
    ax.set_xticks(pos)
    ax.set_xticklabels(labels, rotation=30 if long else 0, ha="right" if long else "center", fontsize=8)


def plot_sobol(sw, path, written):
    so = sw.sobol
    rows = sw.output_order(so["rows"])
    cols = so["columns"]
    P = len(cols)
    n_rows, n_cols = grid_shape(len(rows), 2 if P > 4 else 3)
    w = max(4.6, 0.75 * P + 2.0)
    if len(rows) == 1:
        w = max(w, 7.0)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(w * n_cols, 3.8 * n_rows + 1.0), squeeze=False)
    pos = np.arange(P)
    bw = 0.38
    for ax, name in zip(axes.ravel(), rows):
        r = so["rows"].index(name)
        for key, off, colour, label in (("S1", -bw / 2, "tab:blue", "S1 (first order)"),
                                        ("ST", bw / 2, "tab:orange", "ST (total)")):
            val = so[key][r]
            conf = so[key + "_conf"][r] if so[key + "_conf"] is not None else None
            yerr = None if conf is None else np.where(np.isfinite(conf), conf, 0.0)
            ax.bar(pos + off, np.where(np.isfinite(val), val, 0.0), bw, color=colour, alpha=0.85,
                   label=label if ax is axes.ravel()[0] else None,
                   yerr=yerr, capsize=3, error_kw={"elinewidth": 1.0, "ecolor": "0.15"})
            for j in np.where(~np.isfinite(val))[0]:
                ax.text(pos[j] + off, 0.02, "n/a", ha="center", va="bottom", fontsize=7, rotation=90)
        ax.axhline(0.0, color="0.3", lw=0.8)
        vals = [so[k][r] for k in ("S1", "ST")]
        confs = [so[k + "_conf"][r] if so[k + "_conf"] is not None else np.zeros(P) for k in ("S1", "ST")]
        lo = min([0.0] + [float(np.nanmin(a - np.nan_to_num(c))) for a, c in zip(vals, confs)
                          if np.any(np.isfinite(a))])
        hi = max([1.0] + [float(np.nanmax(a + np.nan_to_num(c))) for a, c in zip(vals, confs)
                          if np.any(np.isfinite(a))])
        ax.set_ylim(lo - 0.05, hi + 0.06)
        param_ticklabels(ax, cols, pos)
        ax.set_ylabel("Sobol index")
        ax.grid(True, axis="y", alpha=0.3)
        if np.any(np.isfinite(so["S1"][r])):
            ax.set_title(f"{pretty(name)}  (\u03a3 S1 = {float(np.nansum(so['S1'][r])):.2f})", fontsize=10)
        else:
            ax.set_title(f"{pretty(name)}  (undefined: the output does not vary)", fontsize=10)
    hide_unused(axes, len(rows))
    attrs = so["attrs"]
    used = attrs.get("base_rows_used")
    used = f"{float(np.asarray(used).ravel()[0]):.0f} base rows" if used is not None else "Saltelli"
    dropped = dropped_note(attrs, "base_rows_dropped", "base row", "base rows")
    fig.legend(loc="upper right", fontsize=8, frameon=False)
    finish(fig, sw, f"Sobol indices ({used}{dropped}; error bars: 95 % bootstrap)", legend_in=1.4)
    save(fig, path, written)


def plot_morris(sw, path, written):
    mo = sw.morris
    rows = sw.output_order(mo["rows"])
    cols = mo["columns"]
    n_rows, n_cols = grid_shape(len(rows), 3)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.4 * n_cols, 4.5 * n_rows + 1.0), squeeze=False)
    for ax, name in zip(axes.ravel(), rows):
        r = mo["rows"].index(name)
        out = sw.output(name)
        factor, units = (out.factor, out.units) if out is not None else (1.0, "1")
        row_units = to_str_list(mo["attrs_mu"].get("row_units")) if mo.get("attrs_mu") is not None else []
        if len(row_units) == len(mo["rows"]):  # stored in display units already (haulsim >= this version)
            factor, units = 1.0, row_units[r]
        mu = mo["mu_star"][r] * factor
        sg = mo["sigma"][r] * factor if mo["sigma"] is not None else np.zeros_like(mu)
        ok = np.isfinite(mu) & np.isfinite(sg)
        if not np.any(ok):
            ax.text(0.5, 0.5, f"{pretty(name)}: no finite mu*", ha="center", va="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        top = max(float(np.max(mu[ok])), float(np.max(sg[ok]))) or 1.0
        ax.plot([0, 1.15 * top], [0, 1.15 * top], color="0.6", ls="--", lw=1.0, label="\u03c3 = \u03bc*")
        ax.scatter(mu[ok], sg[ok], s=40, color="tab:blue", zorder=3)
        xmax = 1.15 * max(float(np.max(mu[ok])), 1e-300)
        ymax = 1.15 * max(float(np.max(sg[ok])), 1e-300)
        for j in np.where(ok)[0]:
            right = mu[j] > 0.55 * xmax
            ax.annotate(cols[j], (mu[j], sg[j]), xytext=(-6 if right else 6, 5), textcoords="offset points",
                        ha="right" if right else "left", fontsize=8)
        ax.set_xlim(0, xmax)
        ax.set_ylim(0, ymax)
        per = f"{units} per parameter range" if units not in ("", "1") else "per parameter range"
        ax.set_xlabel(f"\u03bc* ({per})")
        ax.set_ylabel(f"\u03c3 ({per})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title(pretty(name), fontsize=10)
    hide_unused(axes, len(rows))
    attrs = mo["attrs"]
    dropped = dropped_note(attrs, "trajectories_dropped", "trajectory", "trajectories")
    finish(fig, sw, f"Morris elementary effects{dropped}")
    save(fig, path, written)


def plot_layouts(sw, path, written):
    outs = sw.outputs
    order = sw.layout_order
    L = len(order)
    n_rows, n_cols = grid_shape(len(outs), 4)
    w = max(3.6, 0.9 * L + 1.6)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(w * n_cols, 3.3 * n_rows + 1.3), squeeze=False)
    colour_of = {lay: LAYOUT_COLOURS[k % len(LAYOUT_COLOURS)] for k, lay in enumerate(order)}
    rng = np.random.default_rng(0)
    pos = np.arange(1, L + 1)
    flat = axes.ravel()
    for i, (ax, out) in enumerate(zip(flat, outs)):
        y = out.values
        ylabel = pretty(out.name) + unit_label(out.units)
        limits = sw.limits.get(out.name, [])
        med = float(np.median(y))
        if y.size > 1 and med != 0.0 and float(np.ptp(y)) < 1e-4 * abs(med):
            y = (y - med) / out.factor
            limits = [((b - med) / out.factor, t) for b, t in limits]
            ylabel = f"{pretty(out.name)} \u2212 median{unit_label(out.stored_units)}\nmedian {med:.6g} {out.units}"
        groups = [y[(sw.layouts == lay) & np.isfinite(y)] for lay in order]
        nonempty = [g if g.size else np.array([np.nan]) for g in groups]
        ax.boxplot(nonempty, positions=pos, widths=0.6, showfliers=False,
                   medianprops={"color": "black", "lw": 1.5}, boxprops={"color": "0.35"},
                   whiskerprops={"color": "0.35"}, capprops={"color": "0.35"})
        for k, g in enumerate(groups):
            ax.scatter(pos[k] + rng.uniform(-0.2, 0.2, g.size), g, s=8, alpha=0.6,
                       color=colour_of[order[k]], zorder=3)
        fin = y[np.isfinite(y)]
        if fin.size:
            span = float(np.ptp(fin)) or abs(float(np.max(fin))) or 1.0
            for bound, _ in limits:
                if bound <= float(np.max(fin)) + 0.25 * span:
                    ax.axhline(bound, color="tab:red", ls="--", lw=1.0)
        ax.set_xlim(0.4, L + 0.6)
        ax.set_xticks(pos)
        # layout names under the lowest panel of each column
        if i + n_cols >= len(outs):
            ax.set_xticklabels([f"{lay}\n(n = {g.size})" for lay, g in zip(order, groups)],
                               rotation=25 if L > 1 else 0, ha="right" if L > 1 else "center", fontsize=7)
        else:
            ax.set_xticklabels([])
        ax.tick_params(labelsize=7)
        ax.yaxis.get_offset_text().set_fontsize(7)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_title(pretty(out.name), fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    hide_unused(axes, len(outs))
    if any(sw.limits.values()):
        fig.legend(handles=[Line2D([], [], color="tab:red", ls="--", label="study limit (where within reach)")],
                   loc="upper right", fontsize=8, frameon=False)
    finish(fig, sw, "outputs by consist layout (box: quartiles, whiskers: 1.5 IQR)", left=True, legend_in=2.6)
    save(fig, path, written)


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description="Plot a haulsim sweep HDF5 file to PNGs.")
    ap.add_argument("sweep", help="sweep HDF5 file written by `haulsim sweep -o`")
    ap.add_argument("-o", "--output", metavar="PREFIX",
                    help="prefix of the PNG files (default: the sweep file name without .h5)")
    args = ap.parse_args(argv)

    prefix = args.output
    if prefix is None:
        prefix = args.sweep[:-3] if args.sweep.endswith(".h5") else args.sweep
    try:
        sw = Sweep(args.sweep)
        out_dir = os.path.dirname(prefix) or "."
        if not os.path.isdir(out_dir):
            raise PlotError(f"output directory does not exist: {out_dir} (from -o {prefix})")
        for w in sw.limit_warnings:
            print(f"{PROG}: warning: {w}", file=sys.stderr)
        print(f"{sw.path}: {sw.n_runs} runs; plotting {sw.n_done} done, skipped {sw.n_failed} failed "
              f"and {sw.n_pending} pending")
        written = []
        plot_histograms(sw, prefix + "_histograms.png", written)
        plot_scatter(sw, prefix + "_scatter.png", written)
        for note in sw.notes:
            print(f"note: {note}")
        if any(sw.limits.values()):
            plot_exceedance(sw, prefix + "_exceedance.png", written)
        else:
            print(f"note: no output has a study limit: {prefix}_exceedance.png not written")
        if sw.sobol is not None:
            plot_sobol(sw, prefix + "_sobol.png", written)
        elif sw.method == "saltelli":
            print(f"note: no /sensitivity/sobol/S1 (run `haulsim stats --write {sw.path}`): {prefix}_sobol.png not written")
        if sw.morris is not None:
            plot_morris(sw, prefix + "_morris.png", written)
        elif sw.method == "morris":
            print(f"note: no /sensitivity/morris/mu_star (run `haulsim stats --write {sw.path}`): "
                  f"{prefix}_morris.png not written")
        if sw.layouts is not None:
            plot_layouts(sw, prefix + "_layouts.png", written)
    except PlotError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    print("wrote:")
    for p in written:
        print("  " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
