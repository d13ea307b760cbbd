#!/usr/bin/python3
"""Compares a `haulsim drive` log (DRIVE.log.csv) and summary with the trip file of its
replay by `haulsim run` (driving.mode = "schedule"): at every logged sample time the
lead speed, lead position, largest draft and buff coupler force and largest |a| must
be bit-identical, and so must the trip's peak draft and buff forces, when both runs
cover the same time. Usage: drive_compare.py DRIVE.log.csv DRIVE.summary.txt REPLAY.h5
Exit 0 when identical, 1 with the first differences printed."""
import re
import sys

import h5py
import numpy as np


def main():
    log_path, summary_path, trip_path = sys.argv[1:4]
    with open(log_path) as fh:
        lines = [l for l in fh if not l.startswith("#")]
    names = lines[0].strip().split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]]).reshape(-1, len(names))
    log = {n: data[:, k] for k, n in enumerate(names)}
    with h5py.File(trip_path, "r") as f:
        t = f["/history/time"][:]
        v0 = f["/history/velocity"][:, 0]
        front = f["/history/lead_front_position"][:]
        force = f["/history/coupler_force"][:]
        accel = f["/history/acceleration"][:]
        summary = {k: f["/summary/" + k][()] for k in f["/summary"].keys()}
    # the replay may end earlier (at rest after the last key) or later (it goes on
    # after a quit while moving): compare over the common span
    common = log["time_s"][log["time_s"] <= t[-1]]
    idx = np.searchsorted(t, common)
    bad = 0
    if not np.array_equal(t[idx], common):
        print("sample times differ:", common[t[idx] != common][:5])
        return 1
    rows = np.arange(len(common))
    for name, drive, replay in [
        ("lead speed", log["lead_speed_mps"][rows], v0[idx]),
        ("lead front position", log["lead_front_position_m"][rows], front[idx]),
        ("max coupler force", log["max_coupler_force_N"][rows], force[idx].max(axis=1)),
        ("min coupler force", log["min_coupler_force_N"][rows], force[idx].min(axis=1)),
        ("max |acceleration|", log["max_abs_acceleration_mps2"][rows], np.abs(accel[idx]).max(axis=1)),
    ]:
        diff = np.nonzero(drive != replay)[0]
        if len(diff):
            k = diff[0]
            print(f"{name}: {len(diff)} of {len(rows)} samples differ, first at t = {common[k]} s: "
                  f"drive {drive[k]!r}, replay {replay[k]!r}")
            bad += 1
    text = open(summary_path).read()
    m = re.search(r"exact: trip_time_s (\S+)\s+max_draft_force_N (\S+)\s+max_buff_force_N (\S+)", text)
    if not m:
        print("no exact line in", summary_path)
        return 1
    drive_peaks = (float(m.group(2)), float(m.group(3)))
    replay_peaks = (float(summary["max_draft_force"]), float(summary["max_buff_force"]))
    if drive_peaks != replay_peaks:
        print(f"peak draft/buff forces differ: drive {drive_peaks}, replay {replay_peaks}")
        bad += 1
    if bad:
        return 1
    print(f"identical: {len(rows)} samples (t = 0 to {common[-1]} s), peak draft {drive_peaks[0] / 1e3:.1f} kN, "
          f"peak buff {drive_peaks[1] / 1e3:.1f} kN")
    return 0


if __name__ == "__main__":
    sys.exit(main())
