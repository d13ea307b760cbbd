#!/usr/bin/python3
"""Plot a haulsim trip HDF5 file (written by `haulsim run ... -o TRIP.h5`).

Usage:
    plot_trip.py TRIP.h5 -o PREFIX

Writes
    PREFIX_speed.png             lead speed and speed limit (km/h) against lead front
                                 position (km); traction and dynamic-brake handles
    PREFIX_forces.png            coupler force envelope (max/min per connection, kN)
                                 with the +/-2250 kN criterion; time-vs-connection map
                                 of the coupler force
    PREFIX_energy.png            energy ledger (kWh) with % of traction on the bars
    PREFIX_force_deflection.png  only for 2-vehicle trips (impact tests): coupler force
                                 against deflection of connection 0 (hysteresis loop)
    PREFIX_solver.png            solver steps per simulated second against time, over
                                 the largest draft and buff force in the train (only for
                                 files with /history/solver_steps and two samples or more)
and the set after Figs. 7 to 11 of Wu, Luo & Cole (2014), against distance (km):
    PREFIX_fig7_route_controls.png  (a) track elevation (m), (b) curvature (1/km),
                                 (c) controls: traction and dynamic-brake handles, and the
                                 brake-pipe reduction (kPa)
    PREFIX_fig8a_speed.png       lead speed against the limit and the automatic
                                 driver's target (km/h), air-brake
                                 applications shaded, the mean grade under the train
                                 (per mille) on the right axis
    PREFIX_fig8b_coupler_forces.png  coupler-force envelope per connection (kN) with the
                                 locomotive positions marked; largest draft and buff
                                 force in the train against distance
    PREFIX_fig8c_accelerations.png  largest |acceleration| per vehicle (m/s^2) with the
                                 locomotives marked; largest and smallest acceleration
                                 in the train against distance
    PREFIX_fig9_locomotives.png  each locomotive's tractive and dynamic-brake force (kN)
                                 against its speed (km/h), over its full-handle curve
    PREFIX_fig10_energy_history.png  the energy ledger so far (kWh) against distance
    PREFIX_fig11_energy_composition.png  the composition of the traction energy (%)
and prints the list of files written. Exits non-zero with a message naming the file and
the dataset if the trip file is missing, unreadable or lacks a dataset it needs.

Sign conventions of the trip file: coupler force and deflection are positive in draft
(tension) and negative in buff (compression). In the energy ledger
    traction = dynamic_brake + propulsion_resistance + curving_resistance + air_brake
             + gravitational + kinetic + draft_gear + draft_gear_stored + balance_residual
so every component other than traction is positive when energy leaves the traction
budget (is absorbed, dissipated or stored), which is how the bars are drawn.

Dependencies: h5py, numpy, matplotlib (Debian python3-h5py, python3-numpy,
python3-matplotlib); the Agg backend is used, no display is needed.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

PROG = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "plot_trip.py"

# industry criterion for coupler force (kN), drawn on the envelope plot
CRITERION_KN = 2250.0
# the coupler-force colour map is reduced to at most this many time rows (keeping, in
# each block of rows, the sample of largest magnitude so peaks survive)
MAX_MAP_ROWS = 3000

ENERGY_COMPONENTS = [
    # (dataset under /energy, label)
    ("traction", "traction (budget)"),
    ("dynamic_brake", "dynamic brake"),
    ("propulsion_resistance", "propulsion resistance"),
    ("curving_resistance", "curving resistance"),
    ("air_brake", "air brake"),
    ("gravitational", "gravitational (change)"),
    ("kinetic", "kinetic (change)"),
    ("draft_gear", "draft gear dissipated"),
    ("draft_gear_stored", "draft gear stored"),
    ("balance_residual", "balance residual"),
]

HISTORY_DATASETS = [
    "/history/time",
    "/history/velocity",
    "/history/speed_limit",
    "/history/lead_front_position",
    "/history/traction_handle",
    "/history/dynamic_brake_handle",
    "/history/coupler_force",
]
ENVELOPE_DATASETS = ["/envelopes/connection_max_force", "/envelopes/connection_min_force"]
ENERGY_DATASETS = ["/energy/" + name for name, _ in ENERGY_COMPONENTS]
DEFLECTION_DATASET = "/history/coupler_deflection"


class PlotError(Exception):
    pass


def to_str(value):
    """An HDF5 string attribute or element as str: h5py may give str, bytes, or a
    numpy scalar/array of either."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return ", ".join(to_str(v) for v in value.ravel())
        value = value.ravel()[0]
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8", errors="replace")
    return str(value)


class Trip:
    """Reads every dataset the plots need, checking presence and shape first."""

    def __init__(self, path, group=None):
        """The trip file at `path`, or, with `group` (an open h5py group such as a sweep
        file's /histories/run_<id>), the trip stored in that group."""
        self.path = path
        if group is not None:
            self.path = f"{path}:{group.name}"
            self._read(group)
            return
        if not os.path.exists(path):
            raise PlotError(f"trip file not found: {path}")
        if not os.path.isfile(path):
            raise PlotError(f"not a file: {path}")
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            raise PlotError(f"{path}: cannot open as an HDF5 file ({e})") from None
        with f:
            self._read(f)

    def _need(self, f, name):
        name = name.lstrip("/")  # relative: the same in a file and in a group
        if name not in f:
            hint = ""
            if name.startswith("history/") and "history" not in f:
                hint = " (the trip has no /history group: was it run with output.history = false?)"
            raise PlotError(f"{self.path}: missing dataset /{name}{hint}")
        obj = f[name]
        if not isinstance(obj, h5py.Dataset):
            raise PlotError(f"{self.path}: {name} is not a dataset")
        return np.asarray(obj[()], dtype=float)

    def _read(self, f):
        self.scenario_path = to_str(f.attrs["scenario_path"]) if "scenario_path" in f.attrs else "(unknown scenario)"
        self.status = to_str(f.attrs["trip_status"]) if "trip_status" in f.attrs else ""

        h = {name.rsplit("/", 1)[1]: self._need(f, name) for name in HISTORY_DATASETS}
        env = {name.rsplit("/", 1)[1]: self._need(f, name) for name in ENVELOPE_DATASETS}
        self.energy_J = {name: float(self._need(f, "/energy/" + name)) for name, _ in ENERGY_COMPONENTS}

        t = h["time"]
        n = t.shape[0] if t.ndim == 1 else -1
        if t.ndim != 1:
            raise PlotError(f"{self.path}: /history/time is not 1-D (shape {t.shape})")
        if n < 1:
            raise PlotError(f"{self.path}: /history/time has no samples "
                            "(was the trip run with output.history = false?)")
        vel = h["velocity"]
        if vel.ndim != 2 or vel.shape[0] != n or vel.shape[1] < 1:
            raise PlotError(f"{self.path}: /history/velocity has shape {vel.shape}, expected ({n}, vehicles)")
        self.n_vehicles = vel.shape[1]
        nc = self.n_vehicles - 1
        for key in ("speed_limit", "lead_front_position", "traction_handle", "dynamic_brake_handle"):
            if h[key].shape != (n,):
                raise PlotError(f"{self.path}: /history/{key} has shape {h[key].shape}, expected ({n},)")
        F = h["coupler_force"]
        if F.shape != (n, nc):
            raise PlotError(f"{self.path}: /history/coupler_force has shape {F.shape}, expected ({n}, {nc})")
        for key, arr in env.items():
            if arr.shape != (nc,):
                raise PlotError(f"{self.path}: /envelopes/{key} has shape {arr.shape}, expected ({nc},)")

        self.time_s = t
        self.lead_speed_kmh = vel[:, 0] * 3.6
        self.speed_limit_kmh = h["speed_limit"] * 3.6
        self.lead_front_km = h["lead_front_position"] / 1000.0
        self.traction = h["traction_handle"]
        self.dynamic_brake = h["dynamic_brake_handle"]
        self.coupler_kN = F / 1000.0
        self.env_max_kN = env["connection_max_force"] / 1000.0
        self.env_min_kN = env["connection_min_force"] / 1000.0

        self._read_paper_set(f, n)
        steps = self._optional(f, "/history/solver_steps")
        self.solver_steps = steps if steps is not None and steps.shape == (n,) else None
        self.deflection_mm = None
        if self.n_vehicles == 2:
            d = self._need(f, DEFLECTION_DATASET)
            if d.shape != (n, 1):
                raise PlotError(f"{self.path}: {DEFLECTION_DATASET} has shape {d.shape}, expected ({n}, 1)")
            self.deflection_mm = d[:, 0] * 1000.0

    def _optional(self, f, name):
        name = name.lstrip("/")  # relative, as in _need
        return np.asarray(f[name][()], dtype=float) if name in f and isinstance(f[name], h5py.Dataset) else None

    def _read_paper_set(self, f, n):
        """The datasets of the Fig. 7-11 set (None where the file has none)."""
        self.route_pos_km = self.route_elev_m = self.route_radius_m = None
        pos = self._optional(f, "/route/position")
        if pos is not None:
            self.route_pos_km = pos / 1000.0
            self.route_elev_m = self._need(f, "/route/elevation")
            self.route_radius_m = self._need(f, "/route/curve_radius")
        self.position_m = self._need(f, "/history/position")
        self.acceleration = self._need(f, "/history/acceleration")
        self.velocity = self._need(f, "/history/velocity")
        self.lengths_m = self._need(f, "/train/length")
        self.is_loco = self._need(f, "/train/is_locomotive").astype(bool)
        self.env_accel = self._need(f, "/envelopes/vehicle_max_abs_acceleration")
        self.cyl_kPa = self._need(f, "/history/brake_cylinder_pressure") / 1000.0
        tg = self._optional(f, "/history/target_speed")
        self.target_kmh = None if tg is None or not np.any(np.isfinite(tg)) else tg * 3.6
        ct = self._optional(f, "/controls/time")
        self.controls_time = ct
        self.controls_reduction_kPa = None if ct is None else self._need(f, "/controls/brake_reduction") / 1000.0
        self.controls_emergency = None if ct is None else self._need(f, "/controls/emergency")
        self.loco_vehicle = self._optional(f, "/locomotives/vehicle")
        if self.loco_vehicle is not None:
            self.loco_vehicle = self.loco_vehicle.astype(int)
            self.curve_speed_kmh = self._need(f, "/locomotives/curve_speed") * 3.6
            self.traction_curve_kN = self._need(f, "/locomotives/traction_curve") / 1000.0
            self.db_curve_kN = self._need(f, "/locomotives/dynamic_brake_curve") / 1000.0
            self.loco_traction_kN = self._need(f, "/history/locomotive_traction_force") / 1000.0
            self.loco_db_kN = self._need(f, "/history/locomotive_dynamic_brake_force") / 1000.0
        self.energy_history_J = None
        if "history/energy" in f:
            self.energy_history_J = {name: self._need(f, "/history/energy/" + name)
                                     for name, _ in ENERGY_COMPONENTS if name != "balance_residual"}

    def reduction_at_samples(self):
        """Brake-pipe reduction (kPa) in force at each sample (emergency drawn as the
        full pipe, 600 kPa), from the control changes."""
        if self.controls_time is None or self.controls_time.size == 0:
            return np.zeros_like(self.time_s)
        k = np.searchsorted(self.controls_time, self.time_s, side="right") - 1
        red = np.where(k >= 0, self.controls_reduction_kPa[np.clip(k, 0, None)], 0.0)
        emg = np.where(k >= 0, self.controls_emergency[np.clip(k, 0, None)], 0.0)
        return np.where(emg > 0, 600.0, red)

    def mean_grade_per_mille(self):
        """Mean grade under the train at each sample (per mille, + rising), from the route
        elevation at the lead's front and the rear's end."""
        if self.route_pos_km is None:
            return None
        front = self.lead_front_km * 1000.0
        rear = self.position_m[:, -1] - 0.5 * self.lengths_m[-1]
        pos = self.route_pos_km * 1000.0
        zf, zr = np.interp(front, pos, self.route_elev_m), np.interp(rear, pos, self.route_elev_m)
        return np.where(front > rear, (zf - zr) / np.maximum(front - rear, 1e-9) * 1000.0, 0.0)

    def title(self, what):
        status = f"  [{self.status}]" if self.status else ""
        return f"{what}\n{self.scenario_path}{status}"


def save(fig, path, written):
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)


def plot_speed(trip, path, written):
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True,
                                   gridspec_kw={"height_ratios": [2, 1]})
    x = trip.lead_front_km
    ax1.plot(x, trip.speed_limit_kmh, color="tab:red", lw=1.2, drawstyle="steps-post", label="speed limit")
    ax1.plot(x, trip.lead_speed_kmh, color="tab:blue", lw=1.2, label="lead vehicle speed")
    ax1.set_ylabel("speed (km/h)")
    top = max(float(np.max(trip.speed_limit_kmh)), float(np.max(trip.lead_speed_kmh)), 1.0)
    ax1.set_ylim(bottom=min(0.0, float(np.min(trip.lead_speed_kmh))), top=1.08 * top)
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="best")
    ax1.set_title(trip.title("Speed"))

    ax2.plot(x, trip.traction, color="tab:green", lw=1.2, label="traction handle")
    ax2.plot(x, trip.dynamic_brake, color="tab:purple", lw=1.2, label="dynamic-brake handle")
    ax2.set_ylabel("handle (0 to 1)")
    ax2.set_ylim(-0.05, 1.05)
    ax2.set_xlabel("lead front position (km)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="best")
    fig.tight_layout()
    save(fig, path, written)


def plot_solver(trip, path, written):
    """Where the adaptive solver spent its steps: steps per simulated second between
    samples, over the train's largest draft and buff force."""
    t = trip.time_s
    dt = np.diff(t)
    rate = np.diff(trip.solver_steps) / np.where(dt > 0, dt, np.nan)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True,
                                   gridspec_kw={"height_ratios": [1, 1]})
    ax1.set_title(trip.title(f"Solver steps ({int(trip.solver_steps[-1]):,} in all)"))
    ax1.step(t[1:], np.maximum(rate, 0.1), where="pre", color="tab:blue", lw=0.9)
    ax1.set_yscale("log")
    ax1.set_ylabel("steps per simulated second")
    ax1.grid(True, which="both", alpha=0.3)
    if trip.coupler_kN.shape[1] > 0:
        ax2.plot(t, np.max(trip.coupler_kN, axis=1), color="tab:red", lw=0.9, label="largest draft")
        ax2.plot(t, np.min(trip.coupler_kN, axis=1), color="tab:blue", lw=0.9, label="largest buff")
        ax2.axhline(0.0, color="0.5", lw=0.6)
        ax2.legend(loc="best", fontsize="small")
    ax2.set_ylabel("coupler force (kN)\n+ draft / \u2212 buff")
    ax2.set_xlabel("time (s)")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, path, written)


def reduce_rows(t, F, max_rows):
    """At most max_rows rows of F: in each block of consecutive rows the value of largest
    magnitude per column, at the block's first time."""
    n = F.shape[0]
    if n <= max_rows:
        return t, F
    block = int(np.ceil(n / max_rows))
    starts = np.arange(0, n, block)
    out = np.empty((starts.size, F.shape[1]))
    for i, s in enumerate(starts):
        chunk = F[s:s + block]
        idx = np.argmax(np.abs(chunk), axis=0)
        out[i] = chunk[idx, np.arange(F.shape[1])]
    return t[starts], out


def cell_edges(t):
    """Edges of cells centred on the (increasing) sample times t."""
    if t.size == 1:
        return np.array([t[0] - 0.5, t[0] + 0.5])
    mid = 0.5 * (t[1:] + t[:-1])
    return np.concatenate(([t[0] - (mid[0] - t[0])], mid, [t[-1] + (t[-1] - mid[-1])]))


def plot_forces(trip, path, written):
    nc = trip.coupler_kN.shape[1]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 9), gridspec_kw={"height_ratios": [1, 1.3]})
    ax1.set_title(trip.title("Coupler force"))
    if nc == 0:
        ax1.text(0.5, 0.5, "single vehicle: no connections", ha="center", va="center", transform=ax1.transAxes)
        ax2.set_axis_off()
    else:
        idx = np.arange(nc)
        marker = "o" if nc <= 60 else None
        ax1.fill_between(idx, trip.env_min_kN, trip.env_max_kN, color="0.85", step=None)
        ax1.plot(idx, trip.env_max_kN, color="tab:red", marker=marker, ms=4, label="max (draft)")
        ax1.plot(idx, trip.env_min_kN, color="tab:blue", marker=marker, ms=4, label="min (buff)")
        ax1.axhline(CRITERION_KN, color="k", ls="--", lw=1.0, label=f"\u00b1{CRITERION_KN:.0f} kN criterion")
        ax1.axhline(-CRITERION_KN, color="k", ls="--", lw=1.0)
        ax1.axhline(0.0, color="0.5", lw=0.6)
        lim = 1.1 * max(CRITERION_KN, float(np.max(np.abs(trip.env_max_kN))), float(np.max(np.abs(trip.env_min_kN))))
        ax1.set_ylim(-lim, lim)
        ax1.set_xlim(-0.5, nc - 0.5)
        ax1.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax1.set_xlabel("connection index (0 = behind the lead vehicle)")
        ax1.set_ylabel("coupler force (kN)\n+ draft / \u2212 buff")
        ax1.grid(True, alpha=0.3)
        ax1.legend(loc="best", fontsize="small")

        t, F = reduce_rows(trip.time_s, trip.coupler_kN, MAX_MAP_ROWS)
        vmax = max(float(np.max(np.abs(F))), 1e-9)
        mesh = ax2.pcolormesh(np.arange(nc + 1) - 0.5, cell_edges(t), F, shading="flat", cmap="RdBu_r",
                              vmin=-vmax, vmax=vmax, rasterized=True)
        cb = fig.colorbar(mesh, ax=ax2)
        cb.set_label("coupler force (kN), + draft / \u2212 buff")
        ax2.set_xlim(-0.5, nc - 0.5)
        ax2.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax2.set_xlabel("connection index")
        ax2.set_ylabel("time (s)")
        ax2.set_title("coupler force against time and connection", fontsize="medium")
    fig.tight_layout()
    save(fig, path, written)


def format_percent(p):
    if p == 0.0:
        return "0 %"
    if abs(p) < 0.1:
        return f"{p:.2g} %"
    return f"{p:.1f} %"


def plot_energy(trip, path, written):
    labels = [label for _, label in ENERGY_COMPONENTS]
    kwh = np.array([trip.energy_J[name] / 3.6e6 for name, _ in ENERGY_COMPONENTS])
    traction_J = trip.energy_J["traction"]
    colors = ["tab:green"] + ["tab:orange" if v >= 0 else "tab:blue" for v in kwh[1:]]

    fig, ax = plt.subplots(figsize=(11, 6))
    y = np.arange(len(labels))
    ax.barh(y, kwh, color=colors, edgecolor="k", lw=0.5)
    ax.set_yticks(y)
    ax.set_yticklabels(labels)
    ax.invert_yaxis()
    ax.axvline(0.0, color="k", lw=0.8)
    span = float(np.max(np.abs(kwh))) if np.any(kwh) else 1.0
    small = 0.05 * span
    left = float(np.min(kwh)) - 0.45 * span if float(np.min(kwh)) < -small else -0.03 * span
    ax.set_xlim(left, max(0.0, float(np.max(kwh))) + 0.45 * span)
    for yi, v, (name, _) in zip(y, kwh, ENERGY_COMPONENTS):
        if traction_J > 0.0:
            pct = format_percent(100.0 * trip.energy_J[name] / traction_J)
        else:
            pct = "% n/a"
        text = f"{v:.4g} kWh  ({pct})"
        if v < -small:  # label left of a visible negative bar
            ax.text(v - 0.01 * span, yi, text, va="center", ha="right", fontsize="small")
        else:
            ax.text(max(v, 0.0) + 0.01 * span, yi, text, va="center", ha="left", fontsize="small")
    note = ("traction = sum of the other bars; + = energy leaving the traction budget "
            "(absorbed, dissipated or stored), \u2212 = energy returned to it")
    if traction_J <= 0.0:
        note += "\n(no traction work in this trip: % of traction not defined)"
    ax.set_xlabel("energy (kWh)\n" + note, fontsize="small")
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_title(trip.title("Energy ledger (% of traction)"))
    fig.tight_layout()
    save(fig, path, written)


def plot_force_deflection(trip, path, written):
    d = trip.deflection_mm
    F = trip.coupler_kN[:, 0]
    fig, ax = plt.subplots(figsize=(9, 7))
    ax.plot(d, F, color="tab:blue", lw=1.0, zorder=2)
    sc = ax.scatter(d, F, c=trip.time_s, s=4, cmap="viridis", zorder=3)
    cb = fig.colorbar(sc, ax=ax)
    cb.set_label("time (s)")
    ax.plot(d[0], F[0], "go", ms=7, label=f"start, t = {trip.time_s[0]:.3g} s", zorder=4)
    ax.plot(d[-1], F[-1], "rs", ms=7, label=f"end, t = {trip.time_s[-1]:.3g} s", zorder=4)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("coupler deflection, connection 0 (mm)   + draft / \u2212 buff")
    ax.set_ylabel("coupler force, connection 0 (kN)   + draft / \u2212 buff")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(trip.title("Coupler force against deflection (connection 0)"))
    fig.tight_layout()
    save(fig, path, written)


def shade_applications(ax, x, reduction):
    """Shades the stretches where the automatic brake is applied."""
    on = reduction > 0.0
    first = True
    i = 0
    while i < on.size:
        if on[i]:
            j = i
            while j < on.size and on[j]:
                j += 1
            ax.axvspan(x[i], x[min(j, on.size - 1)], color="tab:orange", alpha=0.25, lw=0,
                       label="air brake applied" if first else None)
            first = False
            i = j
        else:
            i += 1


def plot_fig7(trip, path, written):
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(12, 10), sharex=True)
    if trip.route_pos_km is not None:
        ax1.plot(trip.route_pos_km, trip.route_elev_m, color="tab:brown", lw=1.2)
        curv = np.where(trip.route_radius_m > 0, 1000.0 / np.where(trip.route_radius_m > 0, trip.route_radius_m, 1.0), 0.0)
        ax2.step(trip.route_pos_km, curv, where="post", color="tab:olive", lw=1.0)
    ax1.set_ylabel("elevation (m)")
    ax1.set_title(trip.title("Fig. 7 (a) track elevation, (b) curvature, (c) controls"))
    ax1.grid(True, alpha=0.3)
    ax2.set_ylabel("curvature 1/R (1/km)")
    ax2.grid(True, alpha=0.3)
    x = trip.lead_front_km
    ax3.plot(x, trip.traction, color="tab:green", lw=1.0, label="traction handle")
    ax3.plot(x, -trip.dynamic_brake, color="tab:purple", lw=1.0, label="dynamic-brake handle (drawn < 0)")
    ax3.set_ylabel("handle (−1 to 1)")
    ax3.set_ylim(-1.08, 1.08)
    ax3.grid(True, alpha=0.3)
    ax3b = ax3.twinx()
    ax3b.plot(x, trip.reduction_at_samples(), color="tab:red", lw=1.0, label="brake-pipe reduction")
    ax3b.set_ylabel("brake-pipe reduction (kPa)", color="tab:red")
    ax3b.set_ylim(0, max(180.0, 1.1 * float(np.max(trip.reduction_at_samples()))))
    h1, l1 = ax3.get_legend_handles_labels()
    h2, l2 = ax3b.get_legend_handles_labels()
    ax3.legend(h1 + h2, l1 + l2, loc="lower left", fontsize="small")
    ax3.set_xlabel("lead front position (km)")
    fig.tight_layout()
    save(fig, path, written)


def plot_fig8a(trip, path, written):
    fig, ax = plt.subplots(figsize=(12, 5.5))
    x = trip.lead_front_km
    shade_applications(ax, x, trip.reduction_at_samples())
    ax.plot(x, trip.speed_limit_kmh, color="tab:red", lw=1.2, drawstyle="steps-post", label="speed limit")
    if trip.target_kmh is not None:
        ax.plot(x, trip.target_kmh, color="tab:cyan", lw=0.9, ls="--", label="driver's target")
    ax.plot(x, trip.lead_speed_kmh, color="tab:blue", lw=1.2, label="lead speed")
    ax.set_ylabel("speed (km/h)")
    ax.set_xlabel("lead front position (km)")
    ax.set_ylim(0, 1.15 * max(float(np.max(trip.speed_limit_kmh)), float(np.max(trip.lead_speed_kmh)), 1.0))
    ax.grid(True, alpha=0.3)
    g = trip.mean_grade_per_mille()
    handles, labels = ax.get_legend_handles_labels()
    if g is not None:
        axg = ax.twinx()
        axg.plot(x, g, color="0.45", lw=0.8, label="mean grade under the train")
        axg.axhline(0.0, color="0.6", lw=0.5)
        axg.set_ylabel("grade (per mille, + rising)", color="0.35")
        lim = max(1.0, float(np.max(np.abs(g))))
        axg.set_ylim(-2.2 * lim, 2.2 * lim)
        h2, l2 = axg.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
    ax.legend(handles, labels, loc="lower center", fontsize="small", ncol=5)
    ax.set_title(trip.title("Fig. 8 (a) speed against the limit"))
    fig.tight_layout()
    save(fig, path, written)


def mark_locomotives(ax, idx):
    for k, i in enumerate(idx):
        ax.axvline(i, color="tab:green", lw=1.0, ls=":", label="locomotive" if k == 0 else None)


def plot_fig8b(trip, path, written):
    nc = trip.coupler_kN.shape[1]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12, 9))
    ax1.set_title(trip.title("Fig. 8 (b) coupler forces"))
    if nc == 0:
        ax1.text(0.5, 0.5, "single vehicle: no connections", ha="center", va="center", transform=ax1.transAxes)
        ax2.set_axis_off()
    else:
        idx = np.arange(nc)
        ax1.fill_between(idx, trip.env_min_kN, trip.env_max_kN, color="0.85")
        ax1.plot(idx, trip.env_max_kN, color="tab:red", lw=1.2, label="largest draft")
        ax1.plot(idx, trip.env_min_kN, color="tab:blue", lw=1.2, label="largest buff")
        # a locomotive at vehicle i sits between connections i - 1 and i
        mark_locomotives(ax1, np.flatnonzero(trip.is_loco) - 0.5)
        ax1.axhline(0.0, color="0.5", lw=0.6)
        ax1.set_xlim(-0.5, nc - 0.5)
        ax1.set_xlabel("connection index (0 = behind the lead vehicle)")
        ax1.set_ylabel("coupler force (kN)\n+ draft / − buff")
        ax1.grid(True, alpha=0.3)
        ax1.legend(loc="best", fontsize="small")
        x = trip.lead_front_km
        ax2.plot(x, np.max(trip.coupler_kN, axis=1), color="tab:red", lw=0.8, label="largest draft in the train")
        ax2.plot(x, np.min(trip.coupler_kN, axis=1), color="tab:blue", lw=0.8, label="largest buff in the train")
        ax2.axhline(0.0, color="0.5", lw=0.6)
        ax2.set_xlabel("lead front position (km)")
        ax2.set_ylabel("coupler force (kN)\n+ draft / − buff")
        ax2.grid(True, alpha=0.3)
        ax2.legend(loc="best", fontsize="small")
    fig.tight_layout()
    save(fig, path, written)


def plot_fig8c(trip, path, written):
    n = trip.n_vehicles
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12, 9))
    ax1.set_title(trip.title("Fig. 8 (c) vehicle accelerations"))
    ax1.bar(np.arange(n), trip.env_accel, color=np.where(trip.is_loco, "tab:green", "tab:gray"), width=0.8)
    mark_locomotives(ax1, np.flatnonzero(trip.is_loco))
    ax1.set_xlim(-0.5, n - 0.5)
    ax1.set_xlabel("vehicle index (0 = lead)")
    ax1.set_ylabel("largest |acceleration| (m/s²)")
    ax1.grid(True, axis="y", alpha=0.3)
    ax1.legend(loc="best", fontsize="small")
    x = trip.lead_front_km
    ax2.plot(x, np.max(trip.acceleration, axis=1), color="tab:red", lw=0.7, label="largest in the train")
    ax2.plot(x, np.min(trip.acceleration, axis=1), color="tab:blue", lw=0.7, label="smallest in the train")
    ax2.axhline(0.0, color="0.5", lw=0.6)
    ax2.set_xlabel("lead front position (km)")
    ax2.set_ylabel("acceleration (m/s²)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="best", fontsize="small")
    fig.tight_layout()
    save(fig, path, written)


def plot_fig9(trip, path, written):
    nl = trip.loco_vehicle.size
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), sharey=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, curve, hist, name in ((axes[0], trip.traction_curve_kN, trip.loco_traction_kN, "tractive"),
                                  (axes[1], trip.db_curve_kN, trip.loco_db_kN, "dynamic-brake")):
        ax.plot(trip.curve_speed_kmh, curve[0], color="k", lw=1.5, label="full-handle curve (locomotive 0)")
        for j in range(nl):
            v = trip.velocity[:, trip.loco_vehicle[j]] * 3.6
            used = hist[:, j] > 0.0
            ax.scatter(v[used], hist[used, j], s=3, color=colors[j % len(colors)], alpha=0.5,
                       label=f"locomotive {j} (vehicle {trip.loco_vehicle[j]})")
        ax.set_xlabel("locomotive speed (km/h)")
        ax.set_ylabel(f"{name} force (kN)")
        ax.set_xlim(0, max(10.0, 1.1 * float(np.max(trip.velocity) * 3.6)))
        ax.set_ylim(0, 1.1 * max(1.0, float(np.max(curve))))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small", markerscale=3)
    fig.suptitle(trip.title("Fig. 9 locomotive tractive and dynamic-brake forces"))
    fig.tight_layout()
    save(fig, path, written)


def plot_fig10(trip, path, written):
    fig, ax = plt.subplots(figsize=(12, 6))
    x = trip.lead_front_km
    for name, label in ENERGY_COMPONENTS:
        if name in trip.energy_history_J:
            ax.plot(x, trip.energy_history_J[name] / 3.6e6, lw=1.3, label=label)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("lead front position (km)")
    ax.set_ylabel("energy so far (kWh)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title(trip.title("Fig. 10 energy components over the trip"))
    fig.tight_layout()
    save(fig, path, written)


def plot_fig11(trip, path, written):
    """The traction energy's destinations as shares of it (terms of the ledger
    other than traction; negative terms, energy returned, are listed beside)."""
    e = trip.energy_J
    traction = e["traction"]
    fig, ax = plt.subplots(figsize=(11, 7))
    if traction <= 0.0:
        ax.text(0.5, 0.5, "no traction work in this trip", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
    else:
        parts = [(label, e[name]) for name, label in ENERGY_COMPONENTS[1:] if name != "balance_residual"]
        pos = [(label, v) for label, v in parts if v > 0.0]
        neg = [(label, v) for label, v in parts if v < 0.0]
        vals = np.array([v for _, v in pos])
        labels = [f"{label}\n{100 * v / traction:.3g} %  ({v / 3.6e6:,.0f} kWh)" for label, v in pos]
        wedges, _ = ax.pie(vals, startangle=90, counterclock=False, wedgeprops={"edgecolor": "w"})
        ax.legend(wedges, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
        note = f"traction {traction / 3.6e6:,.1f} kWh = 100 %"
        if neg:
            note += "; returned: " + ", ".join(f"{label} {100 * v / traction:.3g} %" for label, v in neg)
        ax.set_xlabel(note, fontsize="small")
        ax.set_aspect("equal")
    ax.set_title(trip.title("Fig. 11 energy composition (% of traction)"))
    fig.tight_layout()
    save(fig, path, written)


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description="Plot a haulsim trip HDF5 file to PNGs.")
    ap.add_argument("trip", help="trip HDF5 file written by `haulsim run -o`")
    ap.add_argument("-o", "--output", metavar="PREFIX",
                    help="prefix of the PNG files (default: the trip file name without .h5)")
    args = ap.parse_args(argv)

    prefix = args.output
    if prefix is None:
        prefix = args.trip[:-3] if args.trip.endswith(".h5") else args.trip
    try:
        trip = Trip(args.trip)
        out_dir = os.path.dirname(prefix) or "."
        if not os.path.isdir(out_dir):
            raise PlotError(f"output directory does not exist: {out_dir} (from -o {prefix})")
        written = []
        plot_speed(trip, prefix + "_speed.png", written)
        plot_forces(trip, prefix + "_forces.png", written)
        plot_energy(trip, prefix + "_energy.png", written)
        if trip.n_vehicles == 2:
            plot_force_deflection(trip, prefix + "_force_deflection.png", written)
        if trip.solver_steps is not None and trip.time_s.size >= 2:
            plot_solver(trip, prefix + "_solver.png", written)
        plot_fig7(trip, prefix + "_fig7_route_controls.png", written)
        plot_fig8a(trip, prefix + "_fig8a_speed.png", written)
        plot_fig8b(trip, prefix + "_fig8b_coupler_forces.png", written)
        plot_fig8c(trip, prefix + "_fig8c_accelerations.png", written)
        if trip.loco_vehicle is not None and trip.loco_vehicle.size > 0:
            plot_fig9(trip, prefix + "_fig9_locomotives.png", written)
        if trip.energy_history_J is not None:
            plot_fig10(trip, prefix + "_fig10_energy_history.png", written)
        plot_fig11(trip, prefix + "_fig11_energy_composition.png", written)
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
