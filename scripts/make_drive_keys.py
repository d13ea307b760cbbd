#!/usr/bin/python3
"""Writes a key script for `haulsim drive --script` from a trip driven by the automatic
driver: how studies/drive/demo_keys.txt was made.

The automatic driver moves its handles continuously; a person at the desk has 8
notches of throttle and 8 of dynamic brake, and moves them now and then. This
script follows the automatic driver's handle (traction minus dynamic brake, from
the trip file's /controls) with notches that stay at least --dwell seconds (unless
the handle moved by more than a notch and a half), choosing each new notch so that
the time integral of the notch handle stays on that of the continuous one (first-
order error feedback, as a sigma-delta converter does). So the train gets the same
impulse and keeps close to the automatic driver's speed and position. Air-brake
commands are copied as key presses (minimum service, release), --brake-lead seconds
early. Every line carries a comment with the automatic trip's position, speed and
limit at that time, so a person can follow (or drive) the route with the script.

Usage:
  build/haulsim run studies/tdeas_case/trip.toml -o /tmp/auto.h5
  /usr/bin/python3 scripts/make_drive_keys.py /tmp/auto.h5 -o studies/drive/demo_keys.txt
Needs h5py and numpy.
"""
import argparse

import h5py
import numpy as np

NOTCHES = 8


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trip", help="trip HDF5 file of a run with the automatic driver")
    ap.add_argument("-o", "--output", required=True, help="key script to write")
    ap.add_argument("--dwell", type=float, default=15.0, help="shortest time between notch moves (s)")
    ap.add_argument("--grid", type=float, default=0.5, help="the driver's control interval (s)")
    ap.add_argument("--brake-lead", type=float, default=10.0, help="air-brake keys this much earlier (s)")
    a = ap.parse_args()
    with h5py.File(a.trip, "r") as f:
        kt = f["/controls/time"][:]
        tr = f["/controls/traction"][:]
        db = f["/controls/dynamic_brake"][:]
        red = f["/controls/brake_reduction"][:]
        ht = f["/history/time"][:]
        front = f["/history/lead_front_position"][:]
        speed = f["/history/velocity"][:, 0]
        limit = f["/history/speed_limit"][:]
        title = str(f["/"].attrs.get("scenario_path", ""))
    t_end = ht[-1]
    grid = np.arange(0.0, t_end + a.grid / 2, a.grid)
    idx = np.searchsorted(kt, grid, side="right") - 1
    handle = np.where(idx >= 0, tr[idx] - db[idx], 0.0)     # + traction, - dynamic brake
    reduction = np.where(idx >= 0, red[idx], 0.0)

    def where(t):
        k = min(np.searchsorted(ht, t), len(ht) - 1)
        return f"{front[k] / 1000:7.2f} km {speed[k] * 3.6:5.1f} km/h (limit {limit[k] * 3.6:3.0f})"

    # after the final application (the stop at the end), no more power
    applied = np.nonzero(np.diff(np.concatenate([[0.0], reduction])) > 0)[0]
    t_final = grid[applied[-1]] - a.brake_lead if len(applied) else np.inf
    events = {}  # time -> list of keys
    notch = 0
    err = 0.0          # integral of (continuous - notched) handle, handle*s
    last_move = -1e9
    for t, h in zip(grid, handle):
        want = int(np.clip(np.rint(NOTCHES * (h + err / a.dwell)), -NOTCHES, NOTCHES))
        if h == 0.0 and abs(err) < 0.5 * a.dwell / NOTCHES:
            want = 0        # the automatic driver coasts: so do we
        if t >= t_final:
            want = min(want, 0)
        big = abs(NOTCHES * h - notch) > 1.5
        if want != notch and (t - last_move >= a.dwell or big):
            keys = []
            n = notch
            while n != want:  # one notch per key, through idle
                if n > 0 and want < n:
                    keys.append("s"); n -= 1
                elif n < 0 and want > n:
                    keys.append("d"); n += 1
                elif n >= 0 and want > n:
                    keys.append("w"); n += 1
                else:
                    keys.append("e"); n -= 1
            events.setdefault(round(t, 3), []).extend(keys)
            notch = want
            last_move = t
        err += (h - notch / NOTCHES) * a.grid
    # air brake: each change of the reduction, a little early
    prev = 0.0
    for t, r in zip(grid, reduction):
        if r != prev:
            key = "r" if r == 0.0 else ("m" if prev == 0.0 else "b")
            events.setdefault(round(max(0.0, t - a.brake_lead), 3), []).append(key)
            prev = r
    with open(a.output, "w") as out:
        out.write("# Key script for haulsim drive (docs/cli.md, \"drive\"): TIME_S KEY [KEY ...], times in\n")
        out.write("# simulated seconds. w/s throttle notch up/down, e/d dynamic brake up/down, m minimum\n")
        out.write("# service, b further reduction, r release, q quit.\n")
        out.write(f"# Made by scripts/make_drive_keys.py from the automatic driver's trip on {title}:\n")
        out.write(f"# 8 notches, each held at least {a.dwell:g} s; the comments give that trip's position,\n")
        out.write("# speed and limit at each time. The drive ends when the train stands near the route end.\n")
        for t in sorted(events):
            keys = " ".join(events[t])
            out.write(f"{t:8.1f} {keys:<18} # {where(t)}\n")
        out.write(f"{t_end + 120:8.1f} q                  # in case the train is not yet standing near the end\n")


if __name__ == "__main__":
    main()
