#!/usr/bin/env bash
# scripts/tolerance_ensemble.py on a short segment of the case-study trip: its table,
# the draws' references it caches (each draw's wagons heavier than the one before),
# the floor line recomputed here from those references, and the refusals.
# Usage: tolerance_ensemble_test.sh HAULSIM SOURCE_DIR
set -uo pipefail
source "$(dirname "$0")/lib.sh"
cli_setup "$1" "$2" h5py numpy
TE="$SRC/scripts/tolerance_ensemble.py"
# a build directory of its own, so that the cached references land in TMP
mkdir -p "$TMP/build" && ln -s "$(readlink -f "$HS")" "$TMP/build/haulsim"

"$PY" "$TE" "$TMP/build" --segment 40 --draws 3 --settings 2:4e-4,1:1e-4 --keep "$TMP/keep" > "$TMP/out.txt" \
  2> "$TMP/err.txt"
rc=$?
[ $rc -eq 0 ] && pass "exit 0" || { bad "exit $rc"; cat "$TMP/out.txt" "$TMP/err.txt"; exit 1; }
cat "$TMP/out.txt"
"$PY" - "$TMP/build/bench_cache" "$TMP/out.txt" "$TMP/keep" << 'PYEOF' || fail=1
import glob, re, sys
import h5py, numpy as np
cache, out, keep = sys.argv[1], open(sys.argv[2]).read(), sys.argv[3]
ok = True
for f, r in (("2", "0.0004"), ("1", "0.0001")):
    if not re.search(rf"^\s+{f}\s+{r}\s+\d+\s", out, re.M):
        print(f"FAIL: no row for {f} kN, {r} m/s"); ok = False
refs = sorted(glob.glob(f"{cache}/reference_40s*.h5"))
if len(refs) != 3:
    print(f"FAIL: {len(refs)} cached references, expected 3: {refs}"); sys.exit(1)
by_draw = {}
for p in refs:
    m = re.search(r"_draw(\d+)_", p)
    by_draw[int(m.group(1)) if m else 0] = p
masses = [h5py.File(by_draw[k])["train/mass"][:] for k in range(3)]
if not (np.all(masses[1] >= masses[0]) and np.any(masses[1] > masses[0]) and np.all(masses[2] >= masses[1])
        and np.any(masses[2] > masses[1])):
    print("FAIL: the draws' wagons are not heavier one after the other"); ok = False
step = np.max(masses[1] / masses[0]) - 1.0
if not 0.5e-5 < step < 2e-5:
    print(f"FAIL: draw 1's wagons are {step:.3g} heavier, expected 1e-5"); ok = False
# the floor: each reference's peak buff against the references' median, the median of those
buff = np.array([float(h5py.File(by_draw[k])["summary/max_buff_force"][()]) for k in range(3)])
med = np.median(buff)
want = 100 * np.median(np.abs(buff - med) / max(med, 1e3))
# and each reference's worst envelope against the median envelopes (relative to that
# connection's median peak), the median of those
emax = np.array([h5py.File(by_draw[k])["envelopes/connection_max_force"][:] for k in range(3)])
emin = np.array([h5py.File(by_draw[k])["envelopes/connection_min_force"][:] for k in range(3)])
mx, mn = np.median(emax, 0), np.median(emin, 0)
scale = np.maximum(np.maximum(np.abs(mx), np.abs(mn)), 1.0)
worst = np.max(np.maximum(np.abs(emax - mx), np.abs(emin - mn)) / scale, axis=1)
want_env = 100 * np.median(worst)
line = next((l for l in out.splitlines() if l.startswith("floor: the references' own draws")), None)
if line is None or not line.rstrip().endswith(f"{want:8.2f} % {want_env:8.2f} %"):
    print(f"FAIL: floor line {line!r} lacks the recomputed figures {want:.2f} % and {want_env:.2f} %"); ok = False
# the 1 kN row from the kept draws: the median steps, and the median trip's peak buff
# against the references' median trip
draws = [h5py.File(f"{keep}/m_1_0.0001_{k}.h5")["summary"] for k in range(3)]
steps = int(np.median([d["steps"][()] for d in draws]))
dbuff = np.median([float(d["max_buff_force"][()]) for d in draws])
# and its worst envelope: each connection's median envelopes against the references'
files = [h5py.File(f"{keep}/m_1_0.0001_{k}.h5") for k in range(3)]
dmx = np.median([f["envelopes/connection_max_force"][:] for f in files], 0)
dmn = np.median([f["envelopes/connection_min_force"][:] for f in files], 0)
env = 100 * np.max(np.maximum(np.abs(dmx - mx), np.abs(dmn - mn)) / scale)
row = next((l for l in out.splitlines() if re.match(r"^\s+1\s+0.0001\s", l)), "")
cells = row.split()
want_row = (steps, f"{100 * abs(dbuff - med) / max(med, 1e3):.2f}", f"{env:.2f}")
if len(cells) < 9 or (int(cells[2]), cells[5], cells[7]) != want_row:
    print(f"FAIL: the 1 kN row {row!r}: expected steps, peak buff and worst envelope {want_row}"); ok = False
# the last column: the mean trip's worst envelope, against the references' mean trip
rmx, rmn = emax.mean(0), emin.mean(0)
rscale = np.maximum(np.maximum(np.abs(rmx), np.abs(rmn)), 1.0)
amx = np.mean([f["envelopes/connection_max_force"][:] for f in files], 0)
amn = np.mean([f["envelopes/connection_min_force"][:] for f in files], 0)
want_mean = f"{100 * np.max(np.maximum(np.abs(amx - rmx), np.abs(amn - rmn)) / rscale):.2f}"
if len(cells) < 2 or cells[-2] != want_mean:
    print(f"FAIL: the 1 kN row {row!r}: expected the mean trip's worst envelope {want_mean} % last"); ok = False
print("ok: rows, cached draws, the 1 kN row and the floor line match the files" if ok else "")
sys.exit(0 if ok else 1)
PYEOF

# --scheme: the draws run rosenbrock2 (the default is rosenbrock2_midpoint), against
# the same cached references
"$PY" "$TE" "$TMP/build" --segment 40 --draws 3 --settings 1:1e-4 --scheme rosenbrock2 \
  --keep "$TMP/keep_r2" > "$TMP/out_r2.txt" 2> "$TMP/err_r2.txt"
rc=$?
[ $rc -eq 0 ] && pass "--scheme rosenbrock2: exit 0" || { bad "--scheme: exit $rc"; cat "$TMP/err_r2.txt"; }
"$PY" - "$TMP/build/bench_cache" "$TMP/keep_r2" "$TMP/keep" "$TMP/out_r2.txt" << 'PYEOF' || fail=1
import glob, re, sys
import h5py
cache, keep_r2, keep, out = sys.argv[1:]
ok = True
if len(glob.glob(f"{cache}/reference_40s*.h5")) != 3:
    print("FAIL: --scheme computed references of its own"); ok = False
for k in range(3):
    r2 = h5py.File(f"{keep_r2}/m_1_0.0001_{k}.h5")
    toml = r2.attrs["scenario_resolved_toml"]
    toml = toml.decode() if isinstance(toml, bytes) else str(toml)
    if 'scheme = "rosenbrock2"' not in toml:
        print(f"FAIL: draw {k} did not run rosenbrock2"); ok = False
    if r2["summary/steps"][()] == h5py.File(f"{keep}/m_1_0.0001_{k}.h5")["summary/steps"][()]:
        print(f"FAIL: draw {k} took the default's steps"); ok = False
if not re.search(r"solver\.scheme = rosenbrock2(?!_)", open(out).read()):
    print("FAIL: the table does not say which scheme the draws ran"); ok = False
print("ok: --scheme ran the draws with rosenbrock2 against the cached references" if ok else "")
sys.exit(0 if ok else 1)
PYEOF

# --model-set: the references again with a change of the model, on the same controls,
# and the difference of the median trips; the figures recomputed from the cached files
"$PY" "$TE" "$TMP/build" --segment 40 --draws 4 --settings none \
  --model-set 'draft_gears.MT2.smoothing_shape=cubic' > "$TMP/out_m.txt" 2> "$TMP/err_m.txt"
rc=$?
[ $rc -eq 0 ] && pass "--model-set: exit 0" || { bad "--model-set: exit $rc"; cat "$TMP/err_m.txt"; }
cat "$TMP/out_m.txt"
"$PY" - "$TMP/build/bench_cache" "$TMP/out_m.txt" << 'PYEOF' || fail=1
import glob, re, sys
import h5py, numpy as np
cache, out = sys.argv[1], open(sys.argv[2]).read()
ok = True
def toml(p):
    t = h5py.File(p).attrs["scenario_resolved_toml"]
    return t.decode() if isinstance(t, bytes) else str(t)
refs = sorted(glob.glob(f"{cache}/reference_40s*.h5"))
changed = [p for p in refs if 'smoothing_shape = "cubic"' in toml(p)]
plain = [p for p in refs if p not in changed]
if len(changed) != 4 or len(plain) != 4:
    print(f"FAIL: {len(changed)} references with the change and {len(plain)} without, expected 4 and 4"); sys.exit(1)
def draw(p):
    m = re.search(r"_draw(\d+)_", p)
    return int(m.group(1)) if m else 0
changed.sort(key=draw); plain.sort(key=draw)
for k in range(4):
    a = h5py.File(plain[k])["train/mass"][:]
    b = h5py.File(changed[k])["train/mass"][:]
    if not np.array_equal(a, b):
        print(f"FAIL: draw {k}: the changed reference has other masses"); ok = False
def med(paths, key):
    return float(np.median([float(h5py.File(p)[key][()]) for p in paths]))
for name, key in (("peak draft", "summary/max_draft_force"), ("peak buff", "summary/max_buff_force"),
                  ("draft-gear dissipation", "energy/draft_gear")):
    want = 100 * (med(changed, key) - med(plain, key)) / max(abs(med(plain, key)), 1e3)
    line = next((l for l in out.splitlines() if l.startswith(name + " ")), "")
    got = line[len(name):].split()
    if not got or got[0] != f"{want:+.3f}":
        print(f"FAIL: {name}: line {line!r}, expected {want:+.3f} %"); ok = False
    # the resolution as set: the even draws' median against the odd draws'
    even, odd = med(plain[0::2], key), med(plain[1::2], key)
    res = 100 * abs(even - odd) / max(abs(odd), 1e3)
    if len(got) < 3 or got[2] != f"{res:.3f}":
        print(f"FAIL: {name}: resolution in {line!r}, expected {res:.3f} %"); ok = False
if "model change: draft_gears.MT2.smoothing_shape=cubic" not in out:
    print("FAIL: the table does not name the change"); ok = False
print("ok: --model-set's references and figures match the files" if ok else "")
sys.exit(0 if ok else 1)
PYEOF

# refusals: non-zero exit, naming what is wrong
"$PY" "$TE" "$TMP/build" --settings none > /dev/null 2> "$TMP/e5.txt"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--settings none" "$TMP/e5.txt" && pass "--settings none without --model-set refused" \
  || { bad "--settings none: exit $rc"; cat "$TMP/e5.txt"; }
"$PY" "$TE" "$TMP/build" --draws 3 --model-set 'draft_gears.MT2.smoothing_shape=cubic' > /dev/null 2> "$TMP/e6.txt"
rc=$?
[ $rc -ne 0 ] && grep -q -- "4 draws or more" "$TMP/e6.txt" && pass "--model-set with 3 draws refused" \
  || { bad "--model-set, 3 draws: exit $rc"; cat "$TMP/e6.txt"; }
"$PY" "$TE" "$TMP/build" --keep "$TMP/keep" > /dev/null 2> "$TMP/e3.txt"; rc=$?
[ $rc -ne 0 ] && grep -q "already exists" "$TMP/e3.txt" && pass "--keep of an existing directory refused" \
  || { bad "--keep existing: exit $rc"; cat "$TMP/e3.txt"; }
"$PY" "$TE" "$TMP/nobuild" > /dev/null 2> "$TMP/e4.txt"; rc=$?
[ $rc -ne 0 ] && grep -q "nobuild/haulsim: no such file" "$TMP/e4.txt" && pass "a build directory without haulsim" \
  || { bad "no haulsim: exit $rc"; cat "$TMP/e4.txt"; }
"$PY" "$TE" "$TMP/build" --draws 1 > /dev/null 2> "$TMP/e1.txt"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--draws" "$TMP/e1.txt" && pass "--draws 1 refused (exit $rc)" \
  || { bad "--draws 1: exit $rc"; cat "$TMP/e1.txt"; }
"$PY" "$TE" "$TMP/build" --settings 1:x > /dev/null 2> "$TMP/e2.txt"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--settings '1:x'" "$TMP/e2.txt" && pass "--settings 1:x refused (exit $rc)" \
  || { bad "--settings 1:x: exit $rc"; cat "$TMP/e2.txt"; }
exit $fail
