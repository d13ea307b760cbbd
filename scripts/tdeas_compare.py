#!/usr/bin/python3
"""The TDEAS case study against the paper: a markdown table from a trip file.

Usage: tdeas_compare.py TRIP.h5

Prints, for every term the paper reports (Wu, Luo & Cole 2014, Sec. 5), the paper's
figure, haulsim's from TRIP.h5 (written by `haulsim run studies/tdeas_case/trip.toml`)
and the reason for the difference, then the trip's driving figures. The paper's
figures are typed in from its text; everything else is read from the file.
Runs with /usr/bin/python3 and Debian's python3-h5py and python3-numpy.
"""
import os
import sys

import h5py
import numpy as np

# (term under /energy, label, the paper's share of traction in %, or None, its wording,
#  whether the route was built to match it, the reason for a difference)
PAPER_TRACTION_KWH = 18054.77
TERMS = [
    ("dynamic_brake", "dynamic brake", 40.0, "nearly 40 %", False,
     "a prediction: it grows with the route's total fall (see the fall study); the paper's share lies "
     "beyond the falls a 120 km route of the stated character, with every descent within the dynamic "
     "brake's hold, can take"),
    ("propulsion_resistance", "propulsion resistance", 42.48, "42.48 %", False,
     "a prediction: Davis resistance over the same 120 km at similar speeds; the share is larger because "
     "the total is smaller"),
    ("gravitational", "gravitational (change)", 12.0, "about 12 %", True,
     "built: the route's net rise is +70 m, m g dz; the share differs because the total differs"),
    ("curving_resistance", "curving resistance", 5.0, "about 5 %", True,
     "built: curves cover about 30 % of the route, radii 300 to 3000 m"),
    ("air_brake", "air brake", 0.5, "0.5 %", False,
     "a prediction: the final stop only, a minimum service application from 40 km/h; the paper's stop "
     "speed and brake rigging are not published"),
    ("draft_gear", "draft gear dissipated", 2.79e-5, "2.79e-5 %", False,
     "a prediction: the library's MT-2 gear (not fitted; the paper's gear data are not published) "
     "dissipates more in slack run-ins and on the undulating profile"),
]


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    path = argv[1]
    if not os.path.isfile(path):
        print(f"tdeas_compare.py: error: trip file not found: {path}", file=sys.stderr)
        return 1
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        print(f"tdeas_compare.py: error: {path}: cannot open as an HDF5 file ({e})", file=sys.stderr)
        return 1
    with f:
        try:
            E = {k: float(f["energy"][k][()]) for k in f["energy"]}
            S = {k: float(f["summary"][k][()]) for k in f["summary"]}
            z = f["route/elevation"][:]
        except KeyError as e:
            print(f"tdeas_compare.py: error: {path}: missing {e} (not a haulsim trip file?)", file=sys.stderr)
            return 1
    T = E["traction"]
    kwh = lambda j: j / 3.6e6
    dz = np.diff(z)
    print("| term | Wu et al. 2014 (real route) | haulsim (synthetic route) | why they differ |")
    print("|---|---|---|---|")
    print(f"| traction energy | {PAPER_TRACTION_KWH:,.2f} kWh | {kwh(T):,.2f} kWh | the sum of the terms below: "
          f"the route's total fall ({-dz[dz < 0].sum():.0f} m here) sets the dynamic-brake part |")
    for key, label, _, wording, built, why in TERMS:
        share = 100.0 * E[key] / T
        fig = f"{share:.3g} %" if abs(share) < 0.1 else f"{share:.2f} %"
        print(f"| {label} | {wording} | {fig} ({kwh(E[key]):,.1f} kWh) | {why} |")
    print(f"| balance residual | not reported | {abs(E['balance_residual']) / max(abs(v) for v in E.values()):.1e} "
          "of the largest term | the integration error of the ledger |")
    print()
    print(f"- air applications: {int(S['air_applications'])}, before the final stop "
          f"{int(S['applications_before_stop'])}, avoidable {int(S['avoidable_applications'])}")
    print(f"- max draft / buff force: {S['max_draft_force'] / 1e3:.0f} / {S['max_buff_force'] / 1e3:.0f} kN "
          "(paper: below the 2,250 kN criterion)")
    print(f"- max overspeed: {S['max_overspeed'] * 3.6:.1f} km/h; trip time {S['trip_time'] / 3600:.2f} h")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
