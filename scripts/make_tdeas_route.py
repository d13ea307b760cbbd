#!/usr/bin/python3
"""Generate a SYNTHETIC 120 km route for the TDEAS case study.

The TDEAS case study (Wu, Luo & Cole 2014, J. Mod. Transport.) ran a
2+54+2+54 heavy-haul train (11,200 t, 4 x 380 kN / 4.8 MW locomotives,
dynamic brake 230 kN each) over a 120 km Chinese railway whose profile is not
published.  This script builds a seeded, deterministic route of the same
character: long severe grades (two long descents with short 20 per mille
pitches, a ~5 km ascent at 8-10 per mille), gentle sections, tight curves down
to 300 m radius and the corresponding speed restrictions.  It is NOT the real
line.

Output CSV (read by haulsim's route reader):
    position_m,elevation_m,curve_radius_m,speed_limit_kmh
elevation is interpolated linearly between rows; curve radius (0 = tangent)
and speed limit hold from a row until the next row.

After generating, the script re-reads the CSV text, checks every constraint of
the case study brief, prints a summary and exits non-zero if any constraint is
violated.  `--check FILE` only checks an existing file.

Only the standard library and numpy are used; the random stream comes from
random.Random (Mersenne Twister, .random() only), so a given --seed gives the
same file on any Python 3.
"""

import argparse
import contextlib
import io
import random
import sys
from pathlib import Path

import numpy as np

ROUTE_M = 120000
TRAIN_M = 1370              # train length used for the moving-average grade
NET_RISE_CM = 7000          # target end-minus-start elevation (exact)
BASE_ELEV_CM = (38000, 52000)
DEFAULT_SEED = 2014
DEFAULT_SCALE = 2.0         # the shipped route's descent stretch (studies/tdeas_case/README.md)
REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUTPUT = REPO / "studies" / "tdeas_case" / "route.csv"

PITCH_PERMILLE = 20.0
# Descents the dynamic brake can hold: the train-length average descent is at most
# what the four locomotives' dynamic brake, counted at DB_FRACTION of its force, and
# the train's resistance hold at the speed limit there (hold_grade below), less
# DESIGN_MARGIN when the profile is laid out.
DB_FRACTION = 0.8
DESIGN_MARGIN = 0.3         # per mille
VEHICLES = REPO / "data" / "vehicles" / "chinese_heavy_haul.toml"
CONSIST = (("HXD1", 4), ("C80", 108))   # 2L+54W+2L+54W
SPEED_MARGIN_KMH = 5.0      # the driver runs this far below the limit
GENTLE_ADJ_MAX = 2.8        # |grade| bound of the adjustable gentle segments
END_GENTLE_MAX = 1.5        # |grade| bound in the start/end sections
SNAP_M = 40                 # curve ends snap to grade breakpoints this close
LIMIT_SNAP_M = 60           # limit edges snap outward to rows this close

LINE_LIMIT, CURVE_LIMIT, DESCENT_LIMIT, STATION_LIMIT = 80, 60, 70, 45
STATION_M = 2000
CURVE_LIMIT_RADIUS = 600
CURVE_LIMIT_MARGIN = 200
DESCENT_LIMIT_LEAD = 1000
MAX_ATTEMPTS = 500


def hold_grade(v_kmh, fraction=DB_FRACTION):
    """Steepest descent (per mille) the consist holds at v_kmh with `fraction` of its
    locomotives' full dynamic brake plus its Davis resistance (N/kN form, v in km/h),
    from the vehicle library: (f sum F_db(v) + sum R(v)) / (M g) * 1000."""
    import tomllib
    lib = tomllib.loads(VEHICLES.read_text())["vehicle_types"]
    g, force, weight = 9.80665, 0.0, 0.0
    for name, count in CONSIST:
        t = lib[name]
        w = t["mass_t"] * 1000.0 * g
        davis = t["davis_a_N_per_kN"] + t["davis_b_N_per_kN_per_kmh"] * v_kmh + t["davis_c_N_per_kN_per_kmh2"] * v_kmh ** 2
        force += count * davis * w / 1000.0
        weight += count * w
        if t.get("kind") == "locomotive":
            db = t["dynamic_brake"]
            f_db = db["max_force_kN"] * 1000.0
            v = v_kmh / 3.6
            if db.get("max_power_kW") and v * f_db > db["max_power_kW"] * 1000.0:
                f_db = db["max_power_kW"] * 1000.0 / v
            if db.get("fade_speed_kmh") and v_kmh < db["fade_speed_kmh"]:
                f_db *= v_kmh / db["fade_speed_kmh"]
            force += count * fraction * f_db
    return force / weight * 1000.0


class Rng:
    """Thin wrapper using only random.random() (stable across Python versions)."""

    def __init__(self, seed):
        self.r = random.Random(seed)

    def u(self, a, b):
        return a + (b - a) * self.r.random()

    def length(self, a, b, step=10):
        return int(round(self.u(a, b) / step)) * step

    def grade(self, a, b):
        return round(self.u(a, b), 1)

    def chance(self, p):
        return self.r.random() < p

    def pick(self, seq):
        return seq[min(int(self.r.random() * len(seq)), len(seq) - 1)]

    def weighted(self, items, weights):
        x = self.r.random() * sum(weights)
        for it, w in zip(items, weights):
            x -= w
            if x < 0:
                return it
        return items[-1]

    def shuffled(self, seq):
        seq = list(seq)
        for i in range(len(seq) - 1, 0, -1):
            j = min(int(self.r.random() * (i + 1)), i)
            seq[i], seq[j] = seq[j], seq[i]
        return seq


# --------------------------------------------------------------------------
# Vertical profile.  A segment is [length_m, grade_permille, kind] with kind
# 'fixed', 'adj' (gentle, may be re-graded to hit the net rise) or 'pitch'.
# --------------------------------------------------------------------------

def fill(total, make):
    """Segments from make(prev_segment) until exactly `total` metres (each >= 200 m)."""
    segs, left = [], total
    while left > 0:
        ln, g, kind = make(segs[-1] if segs else None)
        if ln >= left or left - ln < 200:
            ln = left
        segs.append([ln, g, kind])
        left -= ln
    return segs


def gentle_section(rng, total):
    def make(_):
        g = 0.0 if rng.chance(0.25) else rng.grade(-2.4, 2.4)
        return rng.length(400, 2500), g, "adj"
    return fill(total, make)


def start_section(rng):
    station = [[rng.length(1200, 1800), 0.0, "fixed"]]
    rest = fill(rng.length(2600, 3000),
                lambda _: (rng.length(500, 1500), rng.grade(-END_GENTLE_MAX, END_GENTLE_MAX), "fixed"))
    return station + rest


def end_section(rng):
    rest = fill(rng.length(2600, 3000),
                lambda _: (rng.length(500, 1500), rng.grade(-END_GENTLE_MAX, END_GENTLE_MAX), "fixed"))
    return rest + [[rng.length(1200, 1800), 0.0, "fixed"]]


def rolling_ascent(rng, total):
    """Moderate climbing country: 3-5.5 per mille, short 6.5-8 pitches, gentle easings."""
    def make(prev):
        steep_ok = prev is None or prev[1] <= 6.0
        kind = rng.weighted(["moderate", "steep", "gentle"], [0.5, 0.25 if steep_ok else 0.0, 0.25])
        if kind == "moderate":
            return rng.length(800, 2200), rng.grade(3.0, 5.5), "fixed"
        if kind == "steep":
            return rng.length(600, 2500), rng.grade(6.5, 8.0), "fixed"
        return rng.length(400, 1200), rng.grade(0.5, 2.5), "fixed"
    return fill(total, make)


def long_ascent(rng):
    """The ~5 km severe ascent at 8-10 per mille, broken by a short easing so no
    stretch steeper than 6 per mille exceeds 4 km."""
    return [
        [rng.length(500, 800), rng.grade(4.0, 5.5), "fixed"],
        [rng.length(2600, 3400), rng.grade(9.2, 9.7), "fixed"],
        [rng.length(300, 500), rng.grade(4.0, 5.5), "fixed"],
        [rng.length(2000, 2600), rng.grade(8.8, 9.6), "fixed"],
        [rng.length(400, 700), rng.grade(3.0, 5.0), "fixed"],
    ]


def descent(rng, n_pitches, scale):
    """A long descent with n short 20 per mille pitches: core grades up to what the
    dynamic brake holds at the line limit, the pitches between gentler neighbours so
    that no train-length window exceeds what it holds at the pitch limit. `scale`
    stretches the core stretches (the fall study)."""
    core_max = min(8.5, hold_grade(LINE_LIMIT - SPEED_MARGIN_KMH) - DESIGN_MARGIN)
    core_min = min(6.2, core_max - 1.5)
    core = lambda _: (rng.length(600, 1500), -rng.grade(core_min, core_max), "fixed")
    stretch = lambda a, b: max(600, int(round(rng.length(a, b) * scale / 10.0)) * 10)
    segs = [[rng.length(400, 800), -rng.grade(3.0, 5.0), "fixed"]]
    segs += fill(stretch(1500, 3000), core)
    pitch_cap = hold_grade(DESCENT_LIMIT - SPEED_MARGIN_KMH) - DESIGN_MARGIN
    for k in range(n_pitches):
        lp = rng.length(300, 500)
        # neighbours of the pitch are longer than TRAIN_M - lp, so the steepest
        # train-length window is lp at 20 plus (TRAIN_M - lp) at the neighbour grade
        g_adj = min(core_max, (TRAIN_M * pitch_cap - PITCH_PERMILLE * lp) / (TRAIN_M - lp))
        segs.append([rng.length(1000, 1500), -rng.grade(max(3.0, g_adj - 1.5), g_adj - 0.05), "fixed"])
        segs.append([lp, -PITCH_PERMILLE, "pitch"])
        segs.append([rng.length(1000, 1600), -rng.grade(max(3.0, g_adj - 1.5), g_adj - 0.05), "fixed"])
        if k + 1 < n_pitches:
            segs += fill(stretch(1000, 2000), core)
    segs += fill(stretch(1500, 3000), core)
    segs.append([rng.length(400, 800), -rng.grade(2.5, 4.5), "fixed"])
    return segs


def rise_cm(segs):
    return sum(int(round(g * ln / 10.0)) if kind != "pitch" else -2 * ln for ln, g, kind in segs)


def build_profile(rng, scale=1.0):
    """Returns (segments, mountain_spans) or None if this draw does not fit. `scale`
    stretches the descents; the rolling ascents then grow with them, so that the
    net rise stays +70 m (the fall study)."""
    # the rolling ascents rise about 4.3 per mille on average; beyond the default
    # descents (scale 1) each extra metre of fall takes 1 / 4.3e-3 m more of them
    d1 = descent(rng, 1, scale)
    d2 = descent(rng, 2, scale)
    extra_fall = 0.0
    if scale != 1.0:
        extra_fall = -(rise_cm(d1) + rise_cm(d2)) / 100.0 * (1.0 - 1.0 / scale)
    grow = 1.0 + max(0.0, extra_fall) / 4.3e-3 / 36000.0
    roll = lambda a, b: int(round(rng.length(a, b) * grow / 10.0)) * 10
    # longer descents and ascents leave less gentle track: the gentle sections A-E
    # (about 28 km at scale 1) shrink to what is left, keeping 3 km for section F
    left = ROUTE_M - sum(s[0] for s in d1 + d2) - 36000 * grow - 7000 - 8600 - 3000
    gk = min(1.0, max(0.15, left / 28000.0)) if scale != 1.0 else 1.0
    gentle = lambda a, b: gentle_section(rng, max(400, int(round(rng.length(a, b) * gk / 10.0)) * 10))
    sections = [
        ("start", start_section(rng), False),
        ("gentle A", gentle(3000, 5000), False),
        ("rolling ascent 1", rolling_ascent(rng, roll(8000, 10000)), False),
        ("long ascent", long_ascent(rng), True),
        ("summit", gentle(2000, 3000), False),
        ("descent 1", d1, True),
        ("gentle B", gentle(6000, 8000), False),
        ("rolling ascent 2", rolling_ascent(rng, roll(9000, 11000)), False),
        ("gentle C", gentle(4000, 6000), False),
        ("rolling ascent 3", rolling_ascent(rng, roll(8000, 10000)), False),
        ("gentle D", gentle(3000, 4000), False),
        ("descent 2", d2, True),
        ("gentle E", gentle(5000, 7000), False),
        ("rolling ascent 4", rolling_ascent(rng, roll(7000, 9000)), False),
        ("gentle F", None, False),
        ("end", end_section(rng), False),
    ]
    used = sum(s[0] for _, segs, _ in sections if segs for s in segs)
    f_len = ROUTE_M - used
    if not 1000 <= f_len <= 30000:
        return None
    sections[14] = ("gentle F", gentle_section(rng, f_len), False)

    segs, spans, pos = [], [], 0
    for name, ss, mountain in sections:
        start = pos
        for s in ss:
            segs.append(s)
            pos += s[0]
        if mountain:
            spans.append((start, pos))
    assert pos == ROUTE_M
    return segs, spans


def to_elevations(rng, segs):
    """Integer-centimetre elevations at the breakpoints, net rise adjusted exactly
    to NET_RISE_CM by re-grading the adjustable gentle segments."""
    dz = []
    for ln, g, kind in segs:
        dz.append(-2 * ln if kind == "pitch" else int(round(g * ln / 10.0)))
    delta = NET_RISE_CM - sum(dz)
    adj = [i for i, s in enumerate(segs) if s[2] == "adj"]
    cap = []
    for i in adj:
        bound = int(GENTLE_ADJ_MAX * segs[i][0] / 10.0)
        cap.append(bound - dz[i] if delta > 0 else dz[i] + bound)
    total_cap = sum(cap)
    if total_cap < abs(delta):
        return None
    sign = 1 if delta > 0 else -1
    given = [abs(delta) * c // total_cap if total_cap else 0 for c in cap]
    rest = abs(delta) - sum(given)
    order = sorted(range(len(adj)), key=lambda k: -(cap[k] - given[k]))
    for k in order:
        if rest == 0:
            break
        if given[k] < cap[k]:
            given[k] += 1
            rest -= 1
    if rest:
        return None
    for k, i in enumerate(adj):
        dz[i] += sign * given[k]
    z0 = int(round(rng.u(*BASE_ELEV_CM)))
    pos, z = [0], [z0]
    for (ln, _, _), d in zip(segs, dz):
        pos.append(pos[-1] + ln)
        z.append(z[-1] + d)
    return pos, z


class Profile:
    """Piecewise-linear elevation in centimetres on integer-metre breakpoints."""

    def __init__(self, pos, zcm):
        self.pos = pos
        self.zcm = zcm
        self.pos_set = set(pos)
        self.np_pos = np.asarray(pos, dtype=float)
        self.np_z = np.asarray(zcm, dtype=float)

    def z_exact(self, p):
        i = int(np.searchsorted(self.np_pos, p, side="right")) - 1
        i = min(max(i, 0), len(self.pos) - 2)
        a, b = self.pos[i], self.pos[i + 1]
        return self.zcm[i] + (self.zcm[i + 1] - self.zcm[i]) * (p - a) / (b - a)

    def round_err(self, p):
        z = self.z_exact(p)
        return abs(z - round(z))

    def best_near(self, p, lo, hi):
        """Position in [lo, hi] nearest p among those whose interpolated elevation
        rounds to centimetres with the smallest error (keeps sub-segment grades
        faithful when a row splits a constant-grade segment)."""
        cands = [(round(self.round_err(q), 6), abs(q - p), q) for q in range(lo, hi + 1)]
        return min(cands)[2]

    def nearest_breakpoint(self, p):
        i = int(np.searchsorted(self.np_pos, p))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(self.pos):
                q = self.pos[j]
                if best is None or abs(q - p) < abs(best - p):
                    best = q
        return best


# --------------------------------------------------------------------------
# Curves
# --------------------------------------------------------------------------

def curves_valid(curves, k):
    s, e, _ = curves[k]
    if not 200 <= e - s <= 1200:
        return False
    if k > 0 and s - curves[k - 1][1] < 100:
        return False
    if k + 1 < len(curves) and curves[k + 1][0] - e < 100:
        return False
    return 0 < s and e < ROUTE_M


def make_curves(rng, spans, prof):
    for _ in range(200):
        curves, s = [], rng.length(300, 1200)
        while True:
            ln = rng.length(200, 1100)
            if s + ln > ROUTE_M - 300:
                break
            curves.append([s, s + ln, 0])
            s += ln + rng.length(150, 2700)
        cov = sum(e - s for s, e, _ in curves) / ROUTE_M
        if not 0.27 <= cov <= 0.33:
            continue
        in_mtn = lambda c: any(a <= c[0] and c[1] <= b for a, b in spans)
        for c in curves:
            if in_mtn(c):
                c[2] = rng.weighted([500, 550, 600, 700, 800, 1000, 1200], [1, 1, 2, 2, 2, 1, 1])
            else:
                c[2] = rng.weighted([500, 600, 800, 1000, 1200, 1500, 2000, 2500, 3000],
                                    [0.5, 1, 2, 2, 2, 2, 1.5, 1, 1])
        cands = [k for k, c in enumerate(curves) if in_mtn(c)]
        n_tight = 4 + (1 if rng.chance(0.5) else 0)
        if len(cands) < n_tight:
            continue
        for j, k in enumerate(rng.shuffled(cands)[:n_tight]):
            c = curves[k]
            c[2] = 300 if j == 0 else rng.pick([300, 320, 350, 380, 400])
            if c[1] - c[0] > 700:
                c[1] = c[0] + rng.length(250, 700)
        # place curve ends on grade breakpoints when close, else where the
        # interpolated elevation is (nearly) a whole centimetre
        for k, c in enumerate(curves):
            for end in (0, 1):
                p = c[end]
                q = prof.nearest_breakpoint(p)
                old = c[end]
                if q != p and abs(q - p) <= SNAP_M:
                    c[end] = q
                    if curves_valid(curves, k):
                        continue
                    c[end] = old
                if p in prof.pos_set:
                    continue
                c[end] = prof.best_near(p, p - 6, p + 6)
                if not curves_valid(curves, k):
                    c[end] = old
        if all(curves_valid(curves, k) for k in range(len(curves))):
            cov = sum(e - s for s, e, _ in curves) / ROUTE_M
            if 0.25 <= cov <= 0.35:
                return curves
    return None


# --------------------------------------------------------------------------
# Speed limits
# --------------------------------------------------------------------------

def required_zones(curves, pitches):
    zones = [(0, STATION_M, STATION_LIMIT), (ROUTE_M - STATION_M, ROUTE_M, STATION_LIMIT)]
    for s, e, r in curves:
        if r < CURVE_LIMIT_RADIUS:
            zones.append((max(0, s - CURVE_LIMIT_MARGIN), min(ROUTE_M, e + CURVE_LIMIT_MARGIN), CURVE_LIMIT))
    for a, b in pitches:
        zones.append((max(0, a - DESCENT_LIMIT_LEAD), b, DESCENT_LIMIT))
    return zones


def limit_pieces(zones):
    edges = sorted({0, ROUTE_M} | {z[0] for z in zones} | {z[1] for z in zones})
    pieces = []
    for a, b in zip(edges[:-1], edges[1:]):
        v = min([LINE_LIMIT] + [z[2] for z in zones if z[0] <= a and b <= z[1]])
        pieces.append([a, b, v])
    return pieces


def merge_pieces(pieces):
    out = []
    for p in pieces:
        if out and out[-1][2] == p[2]:
            out[-1][1] = p[1]
        else:
            out.append(list(p))
    return out


def make_limits(curves, pitches, prof, curve_pts):
    pieces = merge_pieces(limit_pieces(required_zones(curves, pitches)))
    # a short (< 200 m) window of higher limit between two restrictions is closed
    for k in range(1, len(pieces) - 1):
        a, b, v = pieces[k]
        if b - a < 200 and v > pieces[k - 1][2] and v > pieces[k + 1][2]:
            pieces[k][2] = max(pieces[k - 1][2], pieces[k + 1][2])
    pieces = merge_pieces(pieces)
    # move each change point outward (lengthening the restriction) onto a nearby
    # row, or to where the interpolated elevation is a whole centimetre
    rows = sorted(prof.pos_set | curve_pts)
    rows_np = np.asarray(rows)
    for k in range(1, len(pieces)):
        p = pieces[k][0]
        lo_bound, hi_bound = pieces[k - 1][0] + 1, pieces[k][1] - 1
        tighter_right = pieces[k][2] < pieces[k - 1][2]
        if tighter_right:
            lo, hi = max(lo_bound, p - LIMIT_SNAP_M), p
        else:
            lo, hi = p, min(hi_bound, p + LIMIT_SNAP_M)
        i0, i1 = np.searchsorted(rows_np, lo), np.searchsorted(rows_np, hi, side="right")
        near = [int(q) for q in rows_np[i0:i1]]
        if near:
            q = max(near) if tighter_right else min(near)
        elif tighter_right:
            q = prof.best_near(p, max(lo_bound, p - 12), p)
        else:
            q = prof.best_near(p, p, min(hi_bound, p + 12))
        pieces[k - 1][1] = q
        pieces[k][0] = q
    return pieces


# --------------------------------------------------------------------------
# Assembly and output
# --------------------------------------------------------------------------

def fmt_cm(zcm):
    sign = "-" if zcm < 0 else ""
    q, r = divmod(abs(zcm), 100)
    return f"{sign}{q}.{r:02d}"


def generate(seed, scale=1.0):
    for attempt in range(MAX_ATTEMPTS):
        rng = Rng(seed * 1000 + attempt)
        built = build_profile(rng, scale)
        if built is None:
            continue
        segs, spans = built
        elev = to_elevations(rng, segs)
        if elev is None:
            continue
        prof = Profile(*elev)
        pitches, p = [], 0
        for ln, _, kind in segs:
            if kind == "pitch":
                pitches.append((p, p + ln))
            p += ln
        curves = make_curves(rng, spans, prof)
        if curves is None:
            continue
        curve_pts = {c[0] for c in curves} | {c[1] for c in curves}
        limits = make_limits(curves, pitches, prof, curve_pts)
        pts = sorted(prof.pos_set | curve_pts | {l[0] for l in limits} | {ROUTE_M})
        rows = []
        ci = li = 0
        for q in pts:
            while ci < len(curves) and curves[ci][1] <= q:
                ci += 1
            r = curves[ci][2] if ci < len(curves) and curves[ci][0] <= q else 0
            while li + 1 < len(limits) and limits[li][1] <= q:
                li += 1
            zc = int(round(prof.z_exact(q)))
            rows.append((q, zc, r, limits[li][2]))
        # drop rows where nothing changes (collinear elevation, same radius and limit)
        kept = [rows[0]]
        for k in range(1, len(rows) - 1):
            (p0, z0, _, _), (p1, z1, r1, v1), (p2, z2, _, _) = kept[-1], rows[k], rows[k + 1]
            same = r1 == kept[-1][2] and v1 == kept[-1][3]
            if not (same and (z1 - z0) * (p2 - p1) == (z2 - z1) * (p1 - p0)):
                kept.append(rows[k])
        kept.append(rows[-1])
        yield attempt, kept


def csv_text(rows, command, seed):
    lines = [
        "# SYNTHETIC route for the TDEAS case study (Wu, Luo & Cole 2014); NOT the real",
        "# (unpublished) Chinese line profile - generated to match its character only.",
        f"# Generated by: {command}   (seed {seed}); see studies/tdeas_case/README.md",
        "# elevation linear between rows; curve_radius_m (0 = tangent) and speed_limit_kmh hold until the next row",
        "position_m,elevation_m,curve_radius_m,speed_limit_kmh",
    ]
    for q, zc, r, v in rows:
        lines.append(f"{q},{fmt_cm(zc)},{r},{v}")
    return "\n".join(lines) + "\n"


def parse_csv(text):
    header, data = None, []
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None:
            header = cells
            continue
        data.append([float(c) for c in cells])
    cols = {n: np.array([d[i] for d in data]) for i, n in enumerate(header)}
    return header, cols


# --------------------------------------------------------------------------
# Checks and summary
# --------------------------------------------------------------------------

def runs(mask, lengths):
    """(start index, end index exclusive, length) of contiguous True runs."""
    out, i, n = [], 0, len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j < n and mask[j]:
                j += 1
            out.append((i, j, float(lengths[i:j].sum())))
            i = j
        else:
            i += 1
    return out


def window_avg(pos, z, w, starts):
    return (np.interp(starts + w, pos, z) - np.interp(starts, pos, z)) / w * 1000.0


def disjoint_extremes(starts, avg, w, threshold, sign):
    """Greedy: most extreme window, then the next not overlapping it, ... while
    sign*avg >= threshold.  Returns [(start, avg)]."""
    order = np.argsort(-sign * avg)
    picked = []
    for k in order:
        if sign * avg[k] < threshold:
            break
        s = starts[k]
        if all(abs(s - t) >= w for t, _ in picked):
            picked.append((float(s), float(avg[k])))
    return sorted(picked)


def check(text):
    errors = []

    def need(cond, msg):
        if not cond:
            errors.append(msg)

    header, c = parse_csv(text)
    need(header == ["position_m", "elevation_m", "curve_radius_m", "speed_limit_kmh"], f"header {header}")
    pos, z, rad, lim = c["position_m"], c["elevation_m"], c["curve_radius_m"], c["speed_limit_kmh"]
    L = np.diff(pos)
    g = np.diff(z) / L * 1000.0          # per mille, per segment
    tol = 0.05                            # rounding slack on re-derived grades
    need(pos[0] == 0 and pos[-1] == ROUTE_M, "route must run 0..120000 m")
    need(bool(np.all(L > 0)), "positions must increase strictly")
    need(bool(np.all(pos == np.round(pos))), "positions must be whole metres")
    need(bool(np.all(np.abs(z * 100 - np.round(z * 100)) < 1e-6)), "elevations must be 0.01 m")
    length = pos[-1] - pos[0]

    # --- grades
    gmin, gmax = float(g.min()), float(g.max())
    need(abs(gmin + PITCH_PERMILLE) < 1e-9, f"steepest descent {gmin:.3f} (want exactly -20)")
    need(gmax <= 10.0, f"max ascending grade {gmax:.3f} > 10")
    steep = np.abs(g) > 10.0 + tol
    pitch_mask = np.abs(g + PITCH_PERMILLE) < 1e-9
    need(bool(np.all(pitch_mask == steep)), "grades steeper than 10 per mille other than -20 pitches")
    pitches = [(pos[i], pos[j]) for i, j, _ in runs(pitch_mask, L)]
    need(len(pitches) >= 2, f"only {len(pitches)} 20 per mille pitches")
    for a, b in pitches:
        need(300 <= b - a <= 500, f"pitch at {a:.0f} m is {b - a:.0f} m long (want 300-500)")
        for lo, hi in ((a - 1000, a), (b, b + 1000)):
            sel = (pos[:-1] < hi) & (pos[1:] > lo)
            need(bool(np.all((g[sel] <= -3.0 + tol) & (g[sel] >= -9.0 - tol))),
                 f"pitch at {a:.0f} m not embedded in a 3-9 per mille descent ({lo:.0f}-{hi:.0f} m)")
    asc_runs = runs(g > 6.0, L)
    longest_asc = max((r[2] for r in asc_runs), default=0.0)
    need(longest_asc <= 4000, f"ascent > 6 per mille of {longest_asc:.0f} m (max 4000)")

    # train-length moving average: extremes occur with a window end on a row
    starts = np.unique(np.clip(np.concatenate([pos, pos - TRAIN_M]), 0, length - TRAIN_M))
    ma = window_avg(pos, z, TRAIN_M, starts)
    ma_up, ma_down = float(ma.max()), float(-ma.min())
    # every train-length descent within what the dynamic brake holds (DB_FRACTION
    # of its force) at the lowest limit in the window less the driver's margin
    seg_lim = lim[:-1]
    worst_db = (0.0, 0.0, 0.0)  # (descent - hold, start, descent)
    hold_at = {}
    for st, avg in zip(starts, ma):
        if avg >= 0.0:
            continue
        sel = (pos[:-1] < st + TRAIN_M) & (pos[1:] > st)
        v = float(seg_lim[sel].min()) - SPEED_MARGIN_KMH
        if v not in hold_at:
            hold_at[v] = hold_grade(v)
        excess = -avg - hold_at[v]
        if excess > worst_db[0] or worst_db[1] == 0.0 and worst_db[2] == 0.0:
            worst_db = (excess, float(st), float(-avg))
    need(worst_db[0] <= 0.0, f"train-length average descent {worst_db[2]:.2f} per mille at {worst_db[1]:.0f} m "
                             f"is beyond what {100 * DB_FRACTION:.0f} % of the dynamic brake holds there")

    # long severe grades
    s8 = np.arange(0, length - 8000 + 1, 10.0)
    a8 = window_avg(pos, z, 8000, s8)
    long_desc = disjoint_extremes(s8, a8, 8000, 6.0, -1)
    need(len(long_desc) >= 2, f"{len(long_desc)} long descents (8 km avg >= 6 per mille), want >= 2")
    s5 = np.arange(0, length - 5000 + 1, 10.0)
    a5 = window_avg(pos, z, 5000, s5)
    k5 = int(np.argmax(a5))
    need(8.0 <= a5[k5] <= 10.0, f"steepest 5 km ascent averages {a5[k5]:.2f} (want 8-10)")

    net = float(z[-1] - z[0])
    need(abs(net - NET_RISE_CM / 100.0) <= 10.0, f"net rise {net:.2f} m (want 70 +- 10)")

    gentle = float(L[np.abs(g) <= 3.0].sum() / length)
    need(gentle >= 0.15, f"gentle fraction {gentle:.3f} < 0.15")
    total_fall = float(-np.diff(z)[np.diff(z) < 0].sum())
    for lo, hi in ((0, 3000), (length - 3000, length)):
        sel = (pos[:-1] < hi) & (pos[1:] > lo)
        need(bool(np.all(np.abs(g[sel]) <= 2.0)), f"|grade| > 2 per mille within {lo:.0f}-{hi:.0f} m")

    # --- curves (last row's values describe beyond-the-end; ignore it)
    seg_r = rad[:-1]
    curve_runs = runs(seg_r > 0, L)
    curves = []
    for i, j, ln in curve_runs:
        rs = np.unique(seg_r[i:j])
        need(len(rs) == 1, f"curve at {pos[i]:.0f} m changes radius without a tangent")
        curves.append((pos[i], pos[j], float(rs[0])))
    radii = np.array([cv[2] for cv in curves])
    rmin = float(radii.min()) if len(radii) else 0.0
    need(rmin == 300.0, f"minimum radius {rmin:.0f} (want exactly 300)")
    n_tight = int(np.sum((radii >= 300) & (radii <= 400)))
    need(n_tight >= 3, f"only {n_tight} curves of 300-400 m radius")
    need(bool(np.all(((radii >= 300) & (radii <= 400)) | ((radii >= 500) & (radii <= 3000)))),
         "curve radii outside 300-400 / 500-3000 m")
    for s, e, r in curves:
        need(200 <= e - s <= 1200, f"curve at {s:.0f} m is {e - s:.0f} m long (want 200-1200)")
    for (s0, e0, _), (s1, _, _) in zip(curves[:-1], curves[1:]):
        need(s1 - e0 >= 100, f"tangent of {s1 - e0:.0f} m between curves at {e0:.0f} m")
    curve_frac = float(sum(e - s for s, e, _ in curves) / length)
    need(0.25 <= curve_frac <= 0.35, f"curve fraction {curve_frac:.3f} (want 0.25-0.35)")

    # --- speed limits: compare with the required limit metre by metre
    x = np.arange(0, int(length)) + 0.5
    actual = lim[np.searchsorted(pos, x, side="right") - 1]
    req = np.full(x.shape, float(LINE_LIMIT))
    for s, e, v in required_zones([(s, e, r) for s, e, r in curves], pitches):
        m = (x >= s) & (x < e)
        req[m] = np.minimum(req[m], v)
    need(bool(np.all(lim >= STATION_LIMIT)), "speed limit below 45 km/h")
    need(set(np.unique(lim)) <= {45.0, 60.0, 70.0, 80.0}, f"unexpected limits {np.unique(lim)}")
    need(bool(np.all(actual <= req)), "speed limit above a required restriction somewhere")
    mismatch = float(np.mean(actual != req))
    need(mismatch <= 0.02, f"speed limit differs from the rules over {100 * mismatch:.1f} % of the route")

    # --- summary
    print("Synthetic TDEAS route summary")
    print(f"  rows / segments             : {len(pos)} / {len(L)}  (segment length min {L.min():.0f} m, "
          f"median {np.median(L):.0f} m, max {L.max():.0f} m)")
    print(f"  length                      : {length / 1000:.3f} km")
    print(f"  min / max grade             : {gmin:.2f} / {gmax:.2f} per mille")
    print(f"  20 per mille pitches        : {len(pitches)}: " +
          ", ".join(f"{a / 1000:.2f} km ({b - a:.0f} m)" for a, b in pitches))
    print(f"  elevation start / end       : {z[0]:.2f} / {z[-1]:.2f} m   (range {z.min():.2f} - {z.max():.2f} m)")
    print(f"  net rise (end - start)      : {net:+.2f} m")
    print(f"  total fall / total rise     : {total_fall:.2f} m / {total_fall + net:.2f} m")
    print(f"  longest ascent > 6 per mille: {longest_asc:.0f} m")
    print(f"  steepest 5 km ascent        : {a5[k5]:.2f} per mille avg at {s5[k5] / 1000:.2f}-{(s5[k5] + 5000) / 1000:.2f} km")
    print(f"  long descents (8 km avg)    : " +
          ", ".join(f"{s / 1000:.2f}-{(s + 8000) / 1000:.2f} km avg {v:.2f}" for s, v in long_desc))
    print(f"  gentle (|g| <= 3 per mille) : {100 * gentle:.1f} % of the route")
    print(f"  min curve radius            : {rmin:.0f} m  ({len(curves)} curves, {n_tight} of 300-400 m)")
    print(f"  curve fraction              : {100 * curve_frac:.1f} % of the route")
    print(f"  max {TRAIN_M} m moving-avg grade : ascending {ma_up:.2f}, descending {ma_down:.2f} per mille")
    print(f"  dynamic brake holds (at {100 * DB_FRACTION:.0f} %) : {hold_grade(LINE_LIMIT - SPEED_MARGIN_KMH):.2f} per mille at "
          f"{LINE_LIMIT - SPEED_MARGIN_KMH:.0f} km/h, {hold_grade(DESCENT_LIMIT - SPEED_MARGIN_KMH):.2f} at "
          f"{DESCENT_LIMIT - SPEED_MARGIN_KMH:.0f} km/h; closest window {-worst_db[0]:.2f} per mille inside")
    lim_len = {v: float(np.sum(actual == v)) for v in (45, 60, 70, 80)}
    print("  speed limit coverage        : " +
          ", ".join(f"{v} km/h {lim_len[v] / 1000:.1f} km" for v in (45, 60, 70, 80)) +
          f"  (stricter than the rules over {100 * mismatch:.2f} %)")
    return errors


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"random seed (default {DEFAULT_SEED})")
    ap.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                    help="CSV to write (default studies/tdeas_case/route.csv)")
    ap.add_argument("--check", type=Path, metavar="CSV", help="only check an existing route CSV")
    ap.add_argument("--descent-scale", type=float, default=DEFAULT_SCALE,
                    help="stretch the long descents by this factor, with the rolling ascents grown to keep the "
                         f"net rise (the fall study; default {DEFAULT_SCALE:g}, the shipped route)")
    args = ap.parse_args(argv)

    if args.check:
        errors = check(args.check.read_text())
        for e in errors:
            print("VIOLATION:", e, file=sys.stderr)
        return 1 if errors else 0

    command = "/usr/bin/python3 scripts/make_tdeas_route.py"
    if args.seed != DEFAULT_SEED:
        command += f" --seed {args.seed}"
    if args.descent_scale != DEFAULT_SCALE:
        command += f" --descent-scale {args.descent_scale:g}"
    try:
        out_rel = args.output.resolve().relative_to(REPO)
    except ValueError:
        out_rel = args.output
    if args.output.resolve() != DEFAULT_OUTPUT:
        command += f" --output {out_rel}"

    for attempt, rows in generate(args.seed, args.descent_scale):
        text = csv_text(rows, command, args.seed)
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            errors = check(text)
        if errors:  # this draw broke a constraint: draw again (deterministically)
            print(f"attempt {attempt} rejected: " + "; ".join(errors), file=sys.stderr)
            continue
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text)
        print(f"wrote {args.output} (seed {args.seed}, attempt {attempt})")
        sys.stdout.write(buf.getvalue())
        return 0
    print(f"no route satisfying the constraints in {MAX_ATTEMPTS} attempts for seed {args.seed}",
          file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
