#!/usr/bin/python3
"""Synthetic 120-car brake-rig tests for `haulsim calibrate` (docs/measured-data.md).

Writes data/measured/brake_rig_synthetic/: one CSV and one metadata TOML for a
full-service application (170 kPa brake-pipe reduction) and one for an emergency
application, and the campaign README.md. The data are NOT measurements. The cylinder
pressures come from a law that is deliberately different from haulsim's fitted model
(Eqs. (2)-(6) of Wu, Luo & Cole 2014), so that fitting haulsim to them is not circular:

  * the brake signal is a front that leaves the lead at a speed set by the kind of
    application and slows down along the pipe: v(s) = v_lead / (1 + s / s_slow),
    so it reaches distance s after t_a(s) = (s + s^2 / (2 s_slow)) / v_lead;
  * full service: from t_a, a quick-service jump (a fast first-order rise of a fixed
    height) plus the main fill, a first-order lag towards the maximum whose time
    constant grows linearly with the distance from the lead;
  * emergency: a quick-action first stage (a very fast rise to a first-stage
    pressure), a hold, then a slower first-order rise to the emergency maximum, with
    a time constant that also grows with distance;
  * sampled at 50 Hz for 60 s; Gaussian noise on every channel; one channel has a
    constant offset.

Run:  /usr/bin/python3 scripts/make_synthetic_rig.py [--out DIR]
Rerunning reproduces the files byte for byte (fixed seeds, fixed formatting).
Needs only numpy.
"""

import argparse
import os

import numpy as np

SEED = 20140306  # base seed; full service adds 1, emergency adds 2, the 100 kPa service 3

CARS = 120
CAR_LENGTH_M = 12.0               # brake pipe per car; car i is at s = (i + 0.5) * 12 m
INSTRUMENTED = (0, 29, 59, 89, 119)  # vehicle indices (cars 1, 30, 60, 90, 120)
SAMPLE_HZ = 50
DURATION_S = 60.0
NOISE_KPA = 3.0
OFFSET_VEHICLE = 59               # the car-60 gauge reads 8 kPa high
OFFSET_KPA = 8.0

# ---- the "true" generating law -------------------------------------------------
APPLICATIONS = {
    "full_service": dict(
        reduction_kPa=170.0,
        front_speed_mps=185.0,   # v_lead
        front_slow_m=3000.0,     # s_slow
        jump_kPa=50.0,           # quick-service jump ...
        jump_tau_s=0.5,          # ... and its time constant
        max_kPa=420.0,
        tau_lead_s=7.0,          # main-fill time constant at the lead ...
        tau_growth_m=2500.0,     # ... times (1 + s / tau_growth_m)
    ),
    # a partial service application, held out by the shipped calibration: the
    # generating valve gives about 2.55 kPa of cylinder pressure per kPa of reduction
    "service_100kPa": dict(
        reduction_kPa=100.0,
        front_speed_mps=178.0,
        front_slow_m=3000.0,
        jump_kPa=40.0,
        jump_tau_s=0.5,
        max_kPa=255.0,
        tau_lead_s=6.0,
        tau_growth_m=2500.0,
    ),
    "emergency": dict(
        front_speed_mps=250.0,
        front_slow_m=6000.0,
        stage1_kPa=180.0,        # quick-action first stage ...
        stage1_tau_s=0.25,
        hold_s=0.8,              # ... held this long before the second stage starts
        max_kPa=450.0,
        tau_lead_s=3.0,          # second-stage time constant at the lead ...
        tau_growth_m=4000.0,     # ... times (1 + s / tau_growth_m)
    ),
}


def arrival_s(law, s):
    return (s + s * s / (2.0 * law["front_slow_m"])) / law["front_speed_mps"]


def pressure_kpa(application, law, s, t):
    """Cylinder pressure (kPa, gauge) at distance s (m) from the lead, times t (s)."""
    tau = np.maximum(0.0, t - arrival_s(law, s))
    tau_main = law["tau_lead_s"] * (1.0 + s / law["tau_growth_m"])
    if application != "emergency":
        jump = law["jump_kPa"] * (1.0 - np.exp(-tau / law["jump_tau_s"]))
        main = (law["max_kPa"] - law["jump_kPa"]) * (1.0 - np.exp(-tau / tau_main))
        return jump + main
    first = law["stage1_kPa"] * (1.0 - np.exp(-tau / law["stage1_tau_s"]))
    late = np.maximum(0.0, tau - law["hold_s"])
    second = (law["max_kPa"] - law["stage1_kPa"]) * (1.0 - np.exp(-late / tau_main))
    return first + second


def write_test(out_dir, application, seed_add):
    law = APPLICATIONS[application]
    test_id = "rig_" + application
    n = round(DURATION_S * SAMPLE_HZ) + 1
    t = np.arange(n) / SAMPLE_HZ
    rng = np.random.default_rng(SEED + seed_add)
    cols = []
    for v in INSTRUMENTED:
        s = (v + 0.5) * CAR_LENGTH_M
        p = pressure_kpa(application, law, s, t) + rng.normal(0.0, NOISE_KPA, n)
        if v == OFFSET_VEHICLE:
            p = p + OFFSET_KPA
        cols.append(p)
    names = ["p_car_%d" % (v + 1) for v in INSTRUMENTED]
    lines = ["# SYNTHETIC brake-rig test (not a measurement): see README.md",
             "time_s," + ",".join(nm + "_kPa" for nm in names)]
    for i in range(n):
        lines.append("%.2f," % t[i] + ",".join("%.1f" % c[i] for c in cols))
    with open(os.path.join(out_dir, test_id + ".csv"), "w") as f:
        f.write("\n".join(lines) + "\n")

    what = ("a full-service application (170 kPa brake-pipe reduction)" if application == "full_service"
            else "a service application (%.0f kPa brake-pipe reduction)" % law["reduction_kPa"]
            if application != "emergency" else "an emergency application")
    reduction = ('reduction_kPa = %.1f       # brake-pipe reduction\n' % law["reduction_kPa"]
                 if application != "emergency" else "")
    kind = "service" if application.startswith("service") else application
    meta = f"""# Metadata of {test_id}.csv (format: docs/measured-data.md). SYNTHETIC: see README.md.
type = "brake_rig"
data = "{test_id}.csv"
description = "Synthetic 120-car standing brake rig, {what} at t = 0; brake-cylinder pressures of cars 1, 30, 60, 90 and 120 (made by scripts/make_synthetic_rig.py)"
sample_rate_Hz = {SAMPLE_HZ}.0

[brake_rig]
cars = {CARS}
application = "{kind}"
{reduction}car_length_m = {CAR_LENGTH_M:.1f}          # brake pipe per car
time_zero = "application"   # t = 0 when the driver's brake valve is moved

[[channel]]
name = "time"
quantity = "time"
column = "time_s"
unit = "s"
"""
    for v, nm in zip(INSTRUMENTED, names):
        meta += f"""
[[channel]]
name = "{nm}"
quantity = "pressure"
column = "{nm}_kPa"
unit = "kPa"
vehicle = {v}               # car {v + 1} from the lead
"""
        if v == OFFSET_VEHICLE:
            meta += "offset = %.1f                # this gauge reads high by this much\n" % OFFSET_KPA
        meta += "noise = %.1f\n" % NOISE_KPA
    with open(os.path.join(out_dir, test_id + ".toml"), "w") as f:
        f.write(meta)
    for v in INSTRUMENTED:
        s = (v + 0.5) * CAR_LENGTH_M
        p = pressure_kpa(application, law, s, t)
        t90 = t[np.argmax(p >= 0.9 * law["max_kPa"])] if p[-1] >= 0.9 * law["max_kPa"] else float("nan")
        print("%s car %3d: arrival %.2f s, 90 %% at %.1f s, p(60 s) %.1f kPa"
              % (test_id, v + 1, arrival_s(law, s), t90, p[-1]))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(here, "..", "data", "measured", "brake_rig_synthetic"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    write_test(args.out, "full_service", 1)
    write_test(args.out, "emergency", 2)
    write_test(args.out, "service_100kPa", 3)


if __name__ == "__main__":
    main()
