#!/usr/bin/python3
"""Synthetic two-wagon impact tests for `haulsim calibrate` (docs/measured-data.md).

Writes data/measured/impact_synthetic/: one CSV and one metadata TOML per impact
speed, and the campaign README.md. The data are NOT measurements. They come from a
draft-gear model that is deliberately different from haulsim's wedge-spring model
(Eq. (1) of Wu, Luo & Cole 2014), so that fitting haulsim to them is not circular:

  * the gear pair is a spring (a preload that builds up exponentially over the
    first millimetres, a linear part and a power-law stiffening term) plus a
    Coulomb friction force proportional to the spring force, with a Gaussian
    Stribeck peak and sign(velocity) smoothed by tanh, plus a small viscous term;
  * beyond the travel a Hertz-type solid stop with Hunt-Crossley damping;
  * the coupler slack is a dead band, not split evenly between draft and buff;
  * the two wagons are integrated with classical RK4 at a fixed 10 microsecond
    step, then sampled at 2 kHz; Gaussian noise and a force offset are added.

Run:  /usr/bin/python3 scripts/make_synthetic_impacts.py [--out DIR]
Rerunning reproduces the files byte for byte (fixed seeds, fixed formatting).
Needs only numpy (for the seeded noise).
"""

import argparse
import math
import os

import numpy as np

SEED = 20140305  # base seed; each test adds its speed in km/h

# ---- the "true" generating model (SI units) --------------------------------------
MASS_FRONT_KG = 93e3   # vehicle 0: the struck wagon, standing
MASS_REAR_KG = 93e3    # vehicle 1: the running wagon
SPEEDS_KMH = (5.0, 6.0, 7.0)

SLACK_BUFF_M = 4.0e-3   # dead band on the buff side of neutral
SLACK_DRAFT_M = 6.0e-3  # dead band on the draft side (10 mm in all)
TRAVEL_M = 0.166        # gear-pair travel (two 83 mm gears in series)

PRELOAD_N = 150e3       # spring preload, reached over the first few mm ...
PRELOAD_RISE_M = 1.5e-3  # ... with this exponential length
K_LINEAR_N_PER_M = 3.0e6
K_POWER_N = 1.40e6      # power-law term: K_POWER_N * (u / TRAVEL_M) ** N_POWER
N_POWER = 2.5

FRICTION_RATIO = 0.50   # kinetic friction force / spring force
STRIBECK_PEAK = 1.20    # static / kinetic friction
STRIBECK_SPEED_MPS = 0.03  # Gaussian Stribeck width
TANH_SPEED_MPS = 1.0e-3    # sign(v) ~ tanh(v / TANH_SPEED_MPS)
VISCOUS_N_S_PER_M = 40e3

SOLID_K = 1.2e10        # Hertz solid stop: SOLID_K * over**1.5 (N, over in m)
SOLID_DAMPING_S_PER_M = 0.2  # Hunt-Crossley: times (1 + SOLID_DAMPING * over_rate)

STEP_S = 1.0e-5         # RK4 step
SAMPLE_HZ = 2000
DURATION_S = 1.2

# ---- the instruments --------------------------------------------------------------
FORCE_NOISE_KN = 5.0
FORCE_OFFSET_KN = 3.0    # the load cell reads +3 kN unloaded (compression-positive)
DEFLECTION_NOISE_MM = 0.2
SPEED_NOISE_KMH = 0.036  # 0.01 m/s


def spring_force(u):
    """Gear-pair spring force (N) at travel u (m) beyond the slack, u >= 0."""
    r = u / TRAVEL_M
    return (PRELOAD_N * (1.0 - math.exp(-u / PRELOAD_RISE_M)) + K_LINEAR_N_PER_M * u
            + K_POWER_N * r ** N_POWER)


def gear_magnitude(u, q):
    """Force magnitude (N, >= 0) of the gear pair at travel u, loading rate q (m/s)."""
    if u <= 0.0:
        return 0.0
    s = min(u, TRAVEL_M)
    fs = spring_force(s)
    stribeck = 1.0 + (STRIBECK_PEAK - 1.0) * math.exp(-(q / STRIBECK_SPEED_MPS) ** 2)
    f = fs + FRICTION_RATIO * fs * stribeck * math.tanh(q / TANH_SPEED_MPS) + VISCOUS_N_S_PER_M * q
    if u > TRAVEL_M:
        over = u - TRAVEL_M
        f += SOLID_K * over ** 1.5 * max(0.0, 1.0 + SOLID_DAMPING_S_PER_M * q)
    return max(0.0, f)


def connection_force(delta, delta_dot):
    """Coupler force (N), tension positive; delta > 0 is draft (extension)."""
    if delta >= 0.0:
        return gear_magnitude(delta - SLACK_DRAFT_M, delta_dot)
    return -gear_magnitude(-delta - SLACK_BUFF_M, -delta_dot)


def deriv(y):
    x0, v0, x1, v1 = y
    f = connection_force(x0 - x1, v0 - v1)
    # tension pulls the front wagon back and the rear wagon forward
    return (v0, -f / MASS_FRONT_KG, v1, f / MASS_REAR_KG)


def simulate(speed_kmh):
    """Samples (t, force N, deflection m, v_front m/s, v_rear m/s) at SAMPLE_HZ."""
    y = (0.0, 0.0, 0.0, speed_kmh / 3.6)  # t = 0: connection at neutral, closing
    sub = round(1.0 / (SAMPLE_HZ * STEP_S))
    n = round(DURATION_S * SAMPLE_HZ) + 1
    h = STEP_S
    out = []
    for i in range(n):
        x0, v0, x1, v1 = y
        out.append((i / SAMPLE_HZ, connection_force(x0 - x1, v0 - v1), x0 - x1, v0, v1))
        if i == n - 1:
            break
        for _ in range(sub):
            k1 = deriv(y)
            k2 = deriv(tuple(a + 0.5 * h * b for a, b in zip(y, k1)))
            k3 = deriv(tuple(a + 0.5 * h * b for a, b in zip(y, k2)))
            k4 = deriv(tuple(a + h * b for a, b in zip(y, k3)))
            y = tuple(a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e)
                      for a, b, c, d, e in zip(y, k1, k2, k3, k4))
    return np.array(out)


def write_test(out_dir, speed_kmh):
    test_id = "impact_%dkmh" % round(speed_kmh)
    s = simulate(speed_kmh)
    rng = np.random.default_rng(SEED + round(speed_kmh))
    n = len(s)
    # instruments: force written compression-positive, deflection buff-positive
    force_kn = -s[:, 1] / 1e3 + FORCE_OFFSET_KN + rng.normal(0.0, FORCE_NOISE_KN, n)
    defl_mm = -s[:, 2] * 1e3 + rng.normal(0.0, DEFLECTION_NOISE_MM, n)
    vf_kmh = s[:, 3] * 3.6 + rng.normal(0.0, SPEED_NOISE_KMH, n)
    vr_kmh = s[:, 4] * 3.6 + rng.normal(0.0, SPEED_NOISE_KMH, n)
    lines = ["# SYNTHETIC impact test (not a measurement): see README.md",
             "time_s,force_kN,deflection_mm,v_front_kmh,v_rear_kmh"]
    for i in range(n):
        lines.append("%.4f,%.2f,%.3f,%.3f,%.3f"
                     % (s[i, 0], force_kn[i], defl_mm[i], vf_kmh[i], vr_kmh[i]))
    with open(os.path.join(out_dir, test_id + ".csv"), "w") as f:
        f.write("\n".join(lines) + "\n")

    meta = f"""# Metadata of {test_id}.csv (format: docs/measured-data.md). SYNTHETIC: see README.md.
type = "impact"
data = "{test_id}.csv"
description = "Synthetic two-wagon impact: a 93 t wagon at {speed_kmh:g} km/h into a standing 93 t wagon, level track, no brakes (made by scripts/make_synthetic_impacts.py)"
sample_rate_Hz = {SAMPLE_HZ}.0

[impact]
masses_t = [{MASS_FRONT_KG / 1e3:g}.0, {MASS_REAR_KG / 1e3:g}.0]   # front (struck, standing; vehicle 0), rear (running; vehicle 1)
speed_kmh = {speed_kmh:.1f}
time_zero = "neutral"       # t = 0 when the struck connection is at its neutral position

[[channel]]
name = "time"
quantity = "time"
column = "time_s"
unit = "s"

[[channel]]
name = "force"
quantity = "coupler_force"
column = "force_kN"
unit = "kN"
sign = "compression_positive"
offset = {FORCE_OFFSET_KN:.1f}   # the load cell reads this unloaded
noise = {FORCE_NOISE_KN:.1f}

[[channel]]
name = "deflection"
quantity = "deflection"
column = "deflection_mm"
unit = "mm"
sign = "buff_positive"
noise = {DEFLECTION_NOISE_MM:.1f}

[[channel]]
name = "v_front"
quantity = "speed"
column = "v_front_kmh"
unit = "km/h"
vehicle = 0
noise = {SPEED_NOISE_KMH:.3f}

[[channel]]
name = "v_rear"
quantity = "speed"
column = "v_rear_kmh"
unit = "km/h"
vehicle = 1
noise = {SPEED_NOISE_KMH:.3f}
"""
    with open(os.path.join(out_dir, test_id + ".toml"), "w") as f:
        f.write(meta)
    peak = -s[:, 1].min()
    travel = -s[:, 2].min() - SLACK_BUFF_M
    print("%s: peak buff force %.0f kN, gear travel %.1f mm, peak draft force %.0f kN"
          % (test_id, peak / 1e3, travel * 1e3, s[:, 1].max() / 1e3))
    return test_id, peak, travel


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(here, "..", "data", "measured", "impact_synthetic"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for v in SPEEDS_KMH:
        write_test(args.out, v)


if __name__ == "__main__":
    main()
