#!/usr/bin/python3
"""Plot a haulsim calibration output (written by `haulsim calibrate CALIB.toml -o FIT.h5`).

Usage:
    plot_calibration.py FIT.h5 -o PREFIX

Writes, for a draft-gear fit (root attribute model = "draft_gear"):
    PREFIX_loops.png      measured and fitted coupler force (kN) against deflection (mm),
                          one panel per test; plotted with buff (compression, closing)
                          POSITIVE, as Fig. 5 of Wu, Luo & Cole (2014) does, i.e. the
                          opposite of haulsim's sign convention (+ draft)
    PREFIX_histories.png  measured and fitted coupler force (kN, buff positive) against
                          time, one panel per test
for an air-brake fit (model = "air_brake"):
    PREFIX_pressures.png  measured (points) and fitted (lines) brake-cylinder pressure
                          (kPa) of every instrumented car against time, one panel per
                          test (like Fig. 6 of the paper)
and for both:
    PREFIX_residuals.png  the scaled residuals (fitted - measured) / sigma of every test
                          (rows) and channel (columns) against time, with the +/-2 lines;
                          residuals are in haulsim's signs (+ draft), as stored
Every figure carries the fitted parameter values with their standard errors (or "at
lower/upper bound", "not identifiable", "n/a" where /parameters/std_error is NaN) and
the fit summary. Each panel title gives the test id and its role (fit or held out).
The list of files written is printed.

Exit codes: 0 written; 2 bad input (missing or unreadable file, not a calibration
output, i.e. root attribute kind != "calibration", a dataset missing or malformed);
4 output error (the output directory is missing or a PNG cannot be written).
The FIT.h5 layout is described in docs/calibration.md (section "FIT.h5").

Dependencies: h5py, numpy, matplotlib (Debian python3-h5py, python3-numpy,
python3-matplotlib); the Agg backend is used, no display is needed.
"""

import argparse
import math
import os
import re
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

try:  # Python >= 3.11; only used to order the tests as the calibration file lists them
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

PROG = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "plot_calibration.py"

# SI unit of a channel -> (factor, unit shown)
DISPLAY_UNITS = {"N": (1e-3, "kN"), "m": (1e3, "mm"), "Pa": (1e-3, "kPa"), "m/s": (1.0, "m/s"), "s": (1.0, "s")}
ROLE_LABEL = {"fit": "fit", "held_out": "held out (predicted, not fitted)"}
ROLE_SHORT = {"fit": "fit", "held_out": "held out"}
ROLE_COLOR = {"fit": "tab:blue", "held_out": "tab:orange"}
MONO = "DejaVu Sans Mono"
DPI = 120

plt.rcParams.update({
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
})


class InputError(Exception):
    """Bad input: exit code 2."""


class OutputError(Exception):
    """Cannot write an output: exit code 4."""


def to_str(value):
    """An HDF5 string attribute or element as str (h5py may give str, bytes or arrays)."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return ", ".join(to_str(v) for v in value.ravel())
        value = value.ravel()[0]
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8", errors="replace")
    return str(value)


def natural_key(s):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)]


def display(unit):
    """(factor, shown unit) for an SI unit."""
    return DISPLAY_UNITS.get(unit, (1.0, unit))


class Channel:
    def __init__(self, name, time, measured, fitted, residual, unit, sigma, vehicle):
        self.name = name
        self.time = time
        self.measured = measured
        self.fitted = fitted
        self.residual = residual
        self.unit = unit
        self.sigma = sigma
        self.vehicle = vehicle
        self.nrmse = None  # from /tests/<id>/metrics/nrmse (fraction of the measured range)

    def nrmse_percent(self):
        if self.nrmse is not None and math.isfinite(self.nrmse):
            return 100.0 * self.nrmse
        ok = np.isfinite(self.measured) & np.isfinite(self.fitted)
        if not np.any(ok):
            return float("nan")
        rng = float(np.ptp(self.measured[ok]))
        rmse = float(np.sqrt(np.mean((self.fitted[ok] - self.measured[ok]) ** 2)))
        return 100.0 * rmse / rng if rng > 0 else float("nan")


class Test:
    def __init__(self, test_id, role, type_, channels):
        self.id = test_id
        self.role = role
        self.type = type_
        self.channels = channels  # ordered dict name -> Channel

    def title(self):
        return f"{self.id} \u2014 {ROLE_LABEL.get(self.role, self.role)}"


class Fit:
    """Everything the figures need from FIT.h5, checked on reading."""

    def __init__(self, path):
        self.path = path
        if not os.path.exists(path):
            raise InputError(f"file not found: {path}")
        if not os.path.isfile(path):
            raise InputError(f"not a file: {path}")
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            raise InputError(f"{path}: cannot open as an HDF5 file ({e})") from None
        with f:
            kind = to_str(f.attrs["kind"]) if "kind" in f.attrs else None
            if kind != "calibration":
                what = "has no root attribute 'kind'" if kind is None else f"has kind = \"{kind}\""
                raise InputError(f"{path} is not a calibration output ({what}; expected kind = \"calibration\", "
                                 "as written by `haulsim calibrate ... -o FIT.h5`)")
            self._read(f)

    # -- reading helpers ---------------------------------------------------------------
    def _obj(self, f, name, group=False):
        if name not in f:
            raise InputError(f"{self.path}: missing {'group' if group else 'dataset'} {name}")
        obj = f[name]
        if group and not isinstance(obj, h5py.Group):
            raise InputError(f"{self.path}: {name} is not a group")
        if not group and not isinstance(obj, h5py.Dataset):
            raise InputError(f"{self.path}: {name} is not a dataset")
        return obj

    def _num(self, f, name, shape=None):
        obj = self._obj(f, name)
        try:
            a = np.asarray(obj[()], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{self.path}: {name} is not numeric") from None
        if shape is not None and a.shape != shape:
            raise InputError(f"{self.path}: {name} has shape {a.shape}, expected {shape}")
        return a

    def _strs(self, f, name, n=None):
        a = np.atleast_1d(self._obj(f, name)[()])
        out = [to_str(v) for v in a.ravel()]
        if n is not None and len(out) != n:
            raise InputError(f"{self.path}: {name} has {len(out)} entries, expected {n}")
        return out

    def _opt_scalar(self, f, name):
        if name in f and isinstance(f[name], h5py.Dataset):
            try:
                return float(np.asarray(f[name][()], dtype=float).ravel()[0])
            except (TypeError, ValueError, IndexError):
                return None
        return None

    # -- reading -----------------------------------------------------------------------
    def _read(self, f):
        self.model = to_str(f.attrs["model"]) if "model" in f.attrs else ""
        self.loss = to_str(f.attrs["loss"]) if "loss" in f.attrs else ""
        self.residual_kind = to_str(f.attrs["residual"]) if "residual" in f.attrs else ""
        resolved = to_str(f.attrs["calibration_resolved_toml"]) if "calibration_resolved_toml" in f.attrs else ""
        self.title = ""
        order = []
        if tomllib is not None and resolved:
            try:
                cal = tomllib.loads(resolved)
                self.title = str(cal.get("title", ""))
                order = [str(t) for t in list(cal.get("fit", [])) + list(cal.get("validate", []))]
            except (tomllib.TOMLDecodeError, TypeError):
                pass

        # parameters
        names = self._strs(f, "/parameters/name")
        P = len(names)
        if P == 0:
            raise InputError(f"{self.path}: /parameters/name is empty")
        self.p_name = names
        self.p_unit = self._strs(f, "/parameters/unit", P)
        self.p_value = self._num(f, "/parameters/value", (P,))
        self.p_se = self._num(f, "/parameters/std_error", (P,))
        self.p_min = self._num(f, "/parameters/min", (P,)) if "/parameters/min" in f else np.full(P, np.nan)
        self.p_max = self._num(f, "/parameters/max", (P,)) if "/parameters/max" in f else np.full(P, np.nan)
        self.p_at_bound = (self._num(f, "/parameters/at_bound", (P,)) if "/parameters/at_bound" in f
                           else np.zeros(P))
        self.p_ident = (self._num(f, "/parameters/identifiable", (P,)) if "/parameters/identifiable" in f
                        else np.ones(P))

        # the fit as a whole (all optional for the figures)
        self.chi2_reduced = self._opt_scalar(f, "/fit/chi2_reduced")
        self.n_residuals = self._opt_scalar(f, "/fit/residuals")
        self.best_start = self._opt_scalar(f, "/fit/best_start")
        self.notes = []
        if "/fit/notes" in f:
            self.notes = [n for n in self._strs(f, "/fit/notes") if n.strip()]
        self.start_cost = self.start_iter = self.start_term = self.start_usable = None
        if "/starts/cost" in f:
            self.start_cost = self._num(f, "/starts/cost")
            S = self.start_cost.shape[0] if self.start_cost.ndim == 1 else 0
            if "/starts/iterations" in f:
                self.start_iter = self._num(f, "/starts/iterations")
            if "/starts/termination" in f:
                self.start_term = self._strs(f, "/starts/termination")
            self.start_usable = (self._num(f, "/starts/usable") if "/starts/usable" in f else np.ones(S))

        # tests
        tests_g = self._obj(f, "/tests", group=True)
        ids = list(tests_g.keys())
        if not ids:
            raise InputError(f"{self.path}: /tests holds no test")
        known = [t for t in order if t in ids]
        rest = sorted((t for t in ids if t not in known), key=natural_key)
        self.tests = []
        for tid in known + rest:
            self.tests.append(self._read_test(f, tid))
        # fitting tests first, held-out ones after (stable within each)
        self.tests.sort(key=lambda t: 0 if t.role == "fit" else 1)

    def _read_test(self, f, tid):
        base = f"/tests/{tid}"
        g = self._obj(f, base, group=True)
        tname = base + "/time"
        t = self._num(f, tname)
        if t.ndim != 1 or t.size < 1:
            raise InputError(f"{self.path}: {tname} has shape {t.shape}, expected (samples,)")
        n = t.size
        # role and type: group attributes (also accepted on the time dataset)
        attrs = dict(g.attrs)
        for k, v in f[tname].attrs.items():
            attrs.setdefault(k, v)
        role = to_str(attrs.get("role", "fit"))
        type_ = to_str(attrs.get("type", ""))

        meas_g = self._obj(f, base + "/measured", group=True)
        names = None
        if base + "/metrics/channel" in f:
            names = [c for c in self._strs(f, base + "/metrics/channel") if c in meas_g]
        if not names:
            names = sorted(meas_g.keys(), key=natural_key)
        channels = {}
        for c in names:
            m_name, f_name, r_name = (f"{base}/{k}/{c}" for k in ("measured", "fitted", "residual"))
            m = self._num(f, m_name, (n,))
            p = self._num(f, f_name, (n,))
            r = self._num(f, r_name, (n,)) if r_name in f else None
            unit = to_str(f[m_name].attrs.get("units", "")) or to_str(f[f_name].attrs.get("units", ""))
            sigma = None
            if r is not None and "sigma" in f[r_name].attrs:
                try:
                    sigma = float(to_str(f[r_name].attrs["sigma"]))
                except ValueError:
                    sigma = None
            vehicle = None
            if "vehicle" in f[m_name].attrs:
                try:
                    vehicle = int(round(float(to_str(f[m_name].attrs["vehicle"]))))
                except ValueError:
                    vehicle = None
            channels[c] = Channel(c, t, m, p, r, unit, sigma, vehicle)
        # channels the residual did not use are stored measured only (no fitted curve)
        for c in sorted(meas_g.keys(), key=natural_key):
            if c in channels:
                continue
            m_name = f"{base}/measured/{c}"
            m = self._num(f, m_name, (n,))
            unit = to_str(f[m_name].attrs.get("units", ""))
            channels[c] = Channel(c, t, m, None, None, unit, None, None)
        # NRMSE as the report gives it (/tests/<id>/metrics), where present
        mc, mn = base + "/metrics/channel", base + "/metrics/nrmse"
        if mc in f and mn in f:
            names_m = self._strs(f, mc)
            vals = np.atleast_1d(self._num(f, mn))
            if len(names_m) == vals.size:
                for c, v in zip(names_m, vals):
                    if c in channels:
                        channels[c].nrmse = float(v)
        return Test(tid, role, type_, channels)

    # -- text ----------------------------------------------------------------------------
    def parameter_lines(self):
        rows = []
        for i, name in enumerate(self.p_name):
            unit = self.p_unit[i]
            unit = "" if unit in ("1", "") else unit
            v, se = float(self.p_value[i]), float(self.p_se[i])
            if math.isfinite(se) and se > 0:
                val = format_value_se(v, se)
            else:
                if self.p_at_bound[i] < 0:
                    why = "at lower bound"
                elif self.p_at_bound[i] > 0:
                    why = "at upper bound"
                elif self.p_ident[i] == 0:
                    why = "not identifiable"
                elif math.isfinite(se) and se == 0:
                    why = "std. error 0"
                else:
                    why = "n/a"
                val = f"{v:.4g} ({why})"
            lo, hi = float(self.p_min[i]), float(self.p_max[i])
            bounds = f"[{lo:.4g}, {hi:.4g}]" if math.isfinite(lo) and math.isfinite(hi) else ""
            rows.append((name, val, unit, bounds))
        wn = max(len(r[0]) for r in rows)
        wv = max(len(r[1]) for r in rows)
        wu = max(len(r[2]) for r in rows)
        lines = ["Fitted parameters (value \u00b1 1 standard error)    [bounds]"]
        for name, val, unit, bounds in rows:
            lines.append(f"{name:<{wn}} = {val:<{wv}} {unit:<{wu}}  {bounds}".rstrip())
        return lines

    def fit_lines(self):
        lines = ["Fit"]
        if self.loss or self.residual_kind:
            lines.append(f"loss {self.loss or '?'}, residual: {self.residual_kind or '?'}")
        if self.chi2_reduced is not None:
            s = f"reduced \u03c7\u00b2 = {self.chi2_reduced:.3g}"
            if self.n_residuals is not None:
                s += f" ({self.n_residuals:.0f} residuals, {len(self.p_name)} parameters)"
            lines.append(s)
            if self.chi2_reduced > 1.0:
                lines.append("standard errors are scaled by \u221a(reduced \u03c7\u00b2) = "
                             f"{math.sqrt(self.chi2_reduced):.3g}")
        if self.start_cost is not None and self.start_cost.ndim == 1 and self.start_cost.size:
            S = self.start_cost.size
            b = int(self.best_start) if self.best_start is not None else int(np.nanargmin(self.start_cost))
            if 0 <= b < S:
                best = self.start_cost[b]
                near = int(np.sum((self.start_usable > 0) & (self.start_cost <= best * 1.01 + 1e-12)))
                s = f"best start {b} (0-based) of {S}"
                if self.start_term is not None and len(self.start_term) == S:
                    s += f": {self.start_term[b]}"
                if self.start_iter is not None and self.start_iter.size == S:
                    s += f", {self.start_iter[b]:.0f} iterations"
                lines.append(s)
                lines.append(f"{near} of {S} starts end within 1 % of the best cost")
                if self.start_term is not None:
                    nconv = sum(1 for t in self.start_term if t.upper() == "CONVERGENCE")
                    nlim = sum(1 for t in self.start_term if t.upper() == "NO_CONVERGENCE")
                    if nconv < S:
                        s = f"{nconv if nconv else 'none'} of {S} starts converged"
                        if nlim:
                            s += f"; {nlim} stopped at the iteration or time limit (NO_CONVERGENCE)"
                        lines.append(s)
        for n in self.notes:
            lines.append("note: " + n)
        return lines


def format_value_se(v, se):
    """value +- standard error, the error to 2 significant digits and the value to the
    same decimal place."""
    e = math.floor(math.log10(se))
    dec = 1 - e
    if abs(v) >= 1e6 or (abs(v) < 1e-4 and v != 0.0) or dec > 8:
        return f"{v:.4g} \u00b1 {se:.2g}"
    dec = max(dec, 0)
    return f"{v:.{dec}f} \u00b1 {se:.{dec}f}"


def wrap_lines(lines, width):
    out = []
    for line in lines:
        while len(line) > width:
            cut = line.rfind(" ", 0, width)
            cut = width if cut <= 0 else cut
            out.append(line[:cut])
            line = "    " + line[cut:].lstrip()
        out.append(line)
    return out


# ----------------------------------------------------------------------------------------
# figure scaffolding: panels on top, the parameter/fit text box below
CHAR_IN = 0.0752              # width of one DejaVu Sans Mono character at 9 pt (inches)
LINE_IN = 0.155               # height of one 9 pt text line (inches)


def make_figure(fit, panels_w, panels_h, suptitle):
    """A figure with a subfigure for the panels (returned) on top of the parameter and fit
    text box. panels_w, panels_h: the size the panels need (inches)."""
    left = fit.parameter_lines()
    right = fit.fit_lines()
    w_left = max(len(s) for s in left) * CHAR_IN
    width = max(panels_w, 10.0)
    # side by side if both columns fit, else stacked
    right_max_chars = int((width - w_left - 0.8) / CHAR_IN)
    if right_max_chars >= 40:
        right = wrap_lines(right, right_max_chars)
        n_lines = max(len(left), len(right))
        side = True
    else:
        right = wrap_lines(right, int((width - 0.4) / CHAR_IN))
        n_lines = len(left) + 1 + len(right)
        side = False
    box_h = n_lines * LINE_IN + 0.3
    # the title wrapped to the width (13 pt sans: about 0.105 in per character)
    suptitle = "\n".join(textwrap.fill(line, max(30, int((width - 0.3) / 0.105)))
                         for line in suptitle.split("\n"))
    top_h = panels_h + 0.25 * (suptitle.count("\n") + 1)
    fig = plt.figure(figsize=(width, top_h + box_h), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[top_h, box_h])
    top.suptitle(suptitle, fontsize=13)
    bottom.set_facecolor("0.96")
    ax = bottom.add_axes([0, 0, 1, 1])
    ax.set_axis_off()
    y0 = 1.0 - 0.15 / box_h
    x0 = 0.25 / width
    ax.text(x0, y0, "\n".join(left), family=MONO, fontsize=9, va="top", ha="left", transform=ax.transAxes)
    if side:
        x1 = x0 + (w_left + 0.5) / width
        ax.text(x1, y0, "\n".join(right), family=MONO, fontsize=9, va="top", ha="left", transform=ax.transAxes)
    else:
        y1 = y0 - (len(left) + 1) * LINE_IN / box_h
        ax.text(x0, y1, "\n".join(right), family=MONO, fontsize=9, va="top", ha="left", transform=ax.transAxes)
    return fig, top


def panel_figure(fit, panel_w, panel_h, nrows, ncols, suptitle, sharex=False, sharey=False):
    fig, top = make_figure(fit, panel_w * ncols, panel_h * nrows, suptitle)
    axes = top.subplots(nrows, ncols, squeeze=False, sharex=sharex, sharey=sharey)
    return fig, axes


def hide_unused(axes, n):
    flat = axes.ravel()
    for ax in flat[n:]:
        ax.set_visible(False)


def grid_shape(n, max_cols=3):
    ncols = min(n, max_cols)
    return int(math.ceil(n / ncols)), ncols


def save(fig, path, written):
    try:
        fig.savefig(path, dpi=DPI)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e}") from None
    finally:
        plt.close(fig)
    written.append(path)


def suptitle_for(fit, what):
    head = f"{what}: {fit.title}" if fit.title else what
    return f"{head}\n{fit.path}"


# ----------------------------------------------------------------------------------------
# draft gear
def impact_speed_kmh(test):
    for name in ("v_rear",):
        ch = test.channels.get(name)
        if ch is not None and ch.unit == "m/s":
            v = ch.fitted if ch.fitted is not None else ch.measured
            if v.size:
                return abs(float(np.median(v[:5]))) * 3.6
    return None


def test_heading(test):
    s = test.title()
    if test.type == "impact":
        v = impact_speed_kmh(test)
        if v is not None:
            s += f"\nimpact at {v:.1f} km/h"
    return s


def need_channels(fit, test, names):
    missing = [n for n in names if n not in test.channels]
    if missing:
        raise InputError(f"{fit.path}: test {test.id} has no channel {', '.join(missing)} "
                         f"(has: {', '.join(test.channels) or 'none'})")
    for n in names:
        u = test.channels[n].unit
        expected = {"force": "N", "deflection": "m"}.get(n)
        if expected and u != expected:
            raise InputError(f"{fit.path}: /tests/{test.id}/measured/{n} has units '{u}', expected '{expected}'")


def plot_loops(fit, path, written):
    tests = fit.tests
    nrows, ncols = grid_shape(len(tests))
    fig, axes = panel_figure(fit, 5.6, 4.6, nrows, ncols,
                             suptitle_for(fit, "Draft gear: coupler force against deflection, measured and fitted"))
    for ax, test in zip(axes.ravel(), tests):
        need_channels(fit, test, ["force", "deflection"])
        F, d = test.channels["force"], test.channels["deflection"]
        # buff (compression) positive: the opposite of haulsim's convention
        dm, Fm = -d.measured * 1e3, -F.measured * 1e-3
        # a force-against-deflection fit evaluates the gear at the measured deflection
        dp = -(d.fitted if d.fitted is not None else d.measured) * 1e3
        Fp = -F.fitted * 1e-3
        ax.plot(dm, Fm, color="0.25", lw=0.7, alpha=0.8, label="measured", zorder=2)
        ax.plot(dp, Fp, color=ROLE_COLOR.get(test.role, "tab:blue"), lw=1.6,
                label="fitted" if test.role == "fit" else "predicted (held out)", zorder=3)
        ax.axhline(0.0, color="0.6", lw=0.6, zorder=1)
        ax.axvline(0.0, color="0.6", lw=0.6, zorder=1)
        if np.any(np.isfinite(Fm)) and np.any(np.isfinite(Fp)) and np.nanmax(Fm) > 0:
            im, ip = int(np.nanargmax(Fm)), int(np.nanargmax(Fp))
            err = 100.0 * (Fp[ip] - Fm[im]) / Fm[im]
            txt = (f"peak buff force\n measured {Fm[im]:.0f} kN at {dm[im]:.1f} mm\n"
                   f" {'fitted' if test.role == 'fit' else 'predicted'}  {Fp[ip]:.0f} kN at {dp[ip]:.1f} mm\n"
                   f" error {err:+.1f} %")
        else:
            txt = "no buff force measured"
        ax.text(0.03, 0.97, txt, transform=ax.transAxes, va="top", ha="left", fontsize=8.5,
                bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.7", alpha=0.9), zorder=5)
        ax.set_title(test_heading(test), color="k" if test.role == "fit" else "tab:red")
        ax.set_xlabel("deflection (mm)\n+ buff (closing) / \u2212 draft")
        ax.set_ylabel("coupler force (kN)\n+ buff (compression) / \u2212 draft")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right")
    hide_unused(axes, len(tests))
    save(fig, path, written)


def plot_histories(fit, path, written):
    tests = fit.tests
    nrows, ncols = grid_shape(len(tests))
    fig, axes = panel_figure(fit, 5.6, 4.0, nrows, ncols,
                             suptitle_for(fit, "Draft gear: coupler force against time, measured and fitted"))
    for ax, test in zip(axes.ravel(), tests):
        need_channels(fit, test, ["force"])
        F = test.channels["force"]
        ax.plot(F.time, -F.measured * 1e-3, color="0.25", lw=0.7, alpha=0.8, label="measured", zorder=2)
        ax.plot(F.time, -F.fitted * 1e-3, color=ROLE_COLOR.get(test.role, "tab:blue"), lw=1.4,
                label="fitted" if test.role == "fit" else "predicted (held out)", zorder=3)
        ax.axhline(0.0, color="0.6", lw=0.6, zorder=1)
        ax.set_title(test_heading(test), color="k" if test.role == "fit" else "tab:red")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("coupler force (kN)\n+ buff (compression) / \u2212 draft")
        ax.set_xlim(F.time[0], F.time[-1])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    hide_unused(axes, len(tests))
    save(fig, path, written)


# ----------------------------------------------------------------------------------------
# air brake
def car_label(ch):
    if ch.vehicle is not None and ch.vehicle >= 0:
        return f"car {ch.vehicle + 1}"
    m = re.search(r"(\d+)$", ch.name)
    return f"car {m.group(1)}" if m else ch.name


def plot_pressures(fit, path, written):
    tests = fit.tests
    nrows, ncols = grid_shape(len(tests))
    fig, axes = panel_figure(fit, 5.8, 4.6, nrows, ncols,
                             suptitle_for(fit, "Air brake: brake-cylinder pressure, "
                                          "measured (points) and fitted (lines)"),
                             sharey=True)
    for ax, test in zip(axes.ravel(), tests):
        chans = [c for c in test.channels.values() if c.unit == "Pa"]
        if not chans:
            ax.text(0.5, 0.5, "no pressure channel", ha="center", va="center", transform=ax.transAxes)
            ax.set_title(test.title())
            continue
        chans.sort(key=lambda c: (c.vehicle if c.vehicle is not None else 10**9, natural_key(c.name)))
        colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(chans)))
        handles = []
        for ch, col in zip(chans, colors):
            step = max(1, ch.time.size // 1500)  # keep the point cloud readable
            ax.plot(ch.time[::step], ch.measured[::step] * 1e-3, ls="none", marker=".", ms=2.2,
                    color=col, alpha=0.35, zorder=2)
            ax.plot(ch.time, ch.fitted * 1e-3, color=col, lw=1.6, zorder=3)
            handles.append(Line2D([], [], color=col, lw=1.6, label=f"{car_label(ch)}: {ch.nrmse_percent():.1f} %"))
        handles.append(Line2D([], [], ls="none", marker=".", ms=6, color="0.4", label="measured"))
        handles.append(Line2D([], [], color="0.4", lw=1.6,
                              label="fitted" if test.role == "fit" else "predicted"))
        ax.legend(handles=handles, loc="lower right", ncol=2, fontsize=8.5,
                  title="car: NRMSE (RMSE / measured range)", title_fontsize=8.5)
        ax.set_title(test.title(), color="k" if test.role == "fit" else "tab:red")
        ax.set_xlabel("time since the brake application (s)")
        ax.set_ylabel("brake-cylinder pressure (kPa)")
        ax.set_xlim(chans[0].time[0], chans[0].time[-1])
        ax.yaxis.set_tick_params(labelleft=True)
        ax.grid(True, alpha=0.3)
    hide_unused(axes, len(tests))
    save(fig, path, written)


# ----------------------------------------------------------------------------------------
# residuals (both models)
def residual_limit(r):
    """Symmetric y-limit of a residual panel. The whole range, unless a few spikes reach
    more than 2.5 times past the bulk (the 99th percentile of |r|, with 25 % room): then
    the bulk, and the spikes are clipped and marked. At least +-4, so that the +-2 lines
    stand clear."""
    if r.size == 0:
        return 4.0
    a = np.abs(r)
    lim = max(4.0, 1.25 * float(np.percentile(a, 99.0)))
    top = float(np.max(a))
    return max(4.0, top * 1.08) if top <= 2.5 * lim else lim


def plot_residuals(fit, path, written):
    tests = [t for t in fit.tests if any(c.residual is not None for c in t.channels.values())]
    if not tests:
        raise InputError(f"{fit.path}: no /tests/<id>/residual/<channel> dataset")
    chan_names = []
    for t in tests:
        for c in t.channels.values():
            if c.residual is not None and c.name not in chan_names:
                chan_names.append(c.name)
    nrows, ncols = len(tests), len(chan_names)
    note = "residual = (fitted \u2212 measured) / \u03c3 of the channel"
    if fit.model == "draft_gear":
        note += ", in haulsim's signs (+ draft)"
    note += "; grey band: \u00b12"
    row_h = 2.9
    fig, top = make_figure(fit, 3.7 * ncols, row_h * nrows,
                           suptitle_for(fit, "Residuals in noise standard deviations") + "\n" + note)
    rows = top.subfigures(nrows, 1, squeeze=False).ravel() if nrows > 1 else [top.subfigures(1, 1)]
    for i, (test, sub) in enumerate(zip(tests, rows)):
        sub.suptitle(test.title(), x=0.005, ha="left", fontsize=11.5, fontweight="bold",
                     color="k" if test.role == "fit" else "tab:red")
        axes = sub.subplots(1, ncols, squeeze=False, sharex=True).ravel()
        for j, cname in enumerate(chan_names):
            ax = axes[j]
            ch = test.channels.get(cname)
            if ch is None or ch.residual is None:
                ax.text(0.5, 0.5, f"no channel {cname}", ha="center", va="center", transform=ax.transAxes)
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            r = ch.residual
            fin = np.isfinite(r)
            rf = r[fin]
            lim = residual_limit(rf)
            ax.axhspan(-2, 2, color="0.85", zorder=0)
            ax.plot(ch.time, np.clip(r, -lim, lim), color=ROLE_COLOR.get(test.role, "tab:blue"), lw=0.6, zorder=2)
            ax.axhline(2.0, color="k", ls="--", lw=0.8, zorder=3)
            ax.axhline(-2.0, color="k", ls="--", lw=0.8, zorder=3)
            ax.axhline(0.0, color="0.5", lw=0.5, zorder=1)
            ax.set_ylim(-lim, lim)
            ax.set_xlim(ch.time[0], ch.time[-1])
            clipped = fin & (np.abs(r) > lim)
            line2 = ""
            if rf.size:
                rms = float(np.sqrt(np.mean(rf ** 2)))
                out = 100.0 * float(np.mean(np.abs(rf) > 2.0))
                line2 = f"rms {rms:.2g}, {out:.0f} % outside \u00b12"
            if np.any(clipped):
                k = int(np.nanargmax(np.abs(np.where(fin, r, 0.0))))
                up = ch.time[clipped & (r > 0)]
                dn = ch.time[clipped & (r < 0)]
                if dn.size:
                    ax.plot(dn, np.full(dn.size, -lim * 0.97), ls="none", marker="v", ms=3.5, color="tab:red", zorder=5)
                if up.size:
                    ax.plot(up, np.full(up.size, lim * 0.97), ls="none", marker="^", ms=3.5, color="tab:red", zorder=5)
                line2 += f"\noff scale (red marks), largest {r[k]:+.0f} at {ch.time[k]:.3g} s"
            name = car_label(ch) if ch.unit == "Pa" else cname
            sig = ""
            if ch.sigma is not None:
                kf, u = display(ch.unit)
                sig = f", \u03c3 = {ch.sigma * kf:.3g} {u}"
            ax.set_title(f"{name}{sig}\n{line2}", fontsize=9.5)
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel("residual (\u03c3)")
            ax.set_xlabel("time (s)")
    save(fig, path, written)


# ----------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description="Plot a haulsim calibration output (FIT.h5) to PNGs.")
    ap.add_argument("fit", help="calibration output written by `haulsim calibrate ... -o FIT.h5`")
    ap.add_argument("-o", "--output", metavar="PREFIX",
                    help="prefix of the PNG files (default: the input file name without .h5)")
    args = ap.parse_args(argv)
    prefix = args.output
    if prefix is None:
        prefix = args.fit[:-3] if args.fit.endswith(".h5") else args.fit
    written = []
    try:
        fit = Fit(args.fit)
        out_dir = os.path.dirname(prefix) or "."
        if not os.path.isdir(out_dir):
            raise OutputError(f"output directory does not exist: {out_dir} (from -o {prefix})")
        if fit.model == "draft_gear":
            plot_loops(fit, prefix + "_loops.png", written)
            plot_histories(fit, prefix + "_histories.png", written)
        elif fit.model == "air_brake":
            plot_pressures(fit, prefix + "_pressures.png", written)
        else:
            print(f"{PROG}: note: model '{fit.model}' has no model-specific figure; "
                  "writing the residuals only", file=sys.stderr)
        plot_residuals(fit, prefix + "_residuals.png", written)
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except OutputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 4
    print("wrote:")
    for p in written:
        print("  " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
