#!/usr/bin/env bash
# scripts/check_accuracy.py on the DP emergency stop (55 s): the table of its runs, the
# errors as printed recomputed from the kept trip files, the floor, the --spread band,
# the --models medians, and the refusals
# (bad arguments exit 2, a failed run or a scheme without tolerances exit 1, each
# naming what is wrong).
# Usage: check_accuracy_test.sh HAULSIM SOURCE_DIR
set -uo pipefail
source "$(dirname "$0")/lib.sh"
cli_setup "$1" "$2" h5py numpy tomllib
CA="$SRC/scripts/check_accuracy.py"
SC="$SRC/studies/emergency_stop/dp.toml"

"$PY" "$CA" "$SC" --haulsim "$HS" --keep "$TMP/keep" > "$TMP/out.txt" 2> "$TMP/err.txt"
rc=$?
[ $rc -eq 0 ] && pass "exit 0" || { bad "exit $rc"; cat "$TMP/out.txt" "$TMP/err.txt"; exit 1; }
cat "$TMP/out.txt"
for row in "tolerances / 1 (as set)" "tolerances / 4 " "tolerances / 16 = reference" "reference, wagons 1e-05 heavier" \
           "as set, wagons 1e-05 heavier"; do
  grep -qF "$row" "$TMP/out.txt" && pass "row: $row" || bad "no row '$row'"
done
for f in level0 level1 level2 floor moved; do
  [ -s "$TMP/keep/$f.h5" ] && pass "kept $f.h5" || bad "no kept $f.h5"
done
# the printed errors of the run as set, recomputed here from the files
"$PY" - "$TMP/keep" "$TMP/out.txt" << 'PYEOF' || fail=1
import sys, h5py, numpy as np
keep, out = sys.argv[1], open(sys.argv[2]).read()
def peaks(p):
    with h5py.File(p) as f:
        s = f["summary"]
        return (float(s["max_draft_force"][()]), float(s["max_buff_force"][()]),
                f["envelopes/connection_max_force"][:], f["envelopes/connection_min_force"][:],
                int(s["steps"][()]), f["controls/traction"][:], f["controls/time"][:],
                float(f["energy/draft_gear"][()]))
a, r = peaks(f"{keep}/level0.h5"), peaks(f"{keep}/level2.h5")
d = 100 * abs(a[0] - r[0]) / r[0]
scale = np.maximum(np.maximum(np.abs(r[2]), np.abs(r[3])), 1.0)
env = np.maximum(np.abs(a[2] - r[2]), np.abs(a[3] - r[3])) / scale
line = next(l for l in out.splitlines() if l.startswith("tolerances / 1 (as set)"))
cols = line.split()
gear = 100 * abs(a[7] - r[7]) / max(abs(r[7]), 1.0)
want = [f"{d:.3f}", f"{100 * env.max():.3f}", str(int(np.argmax(env))), f"{gear:.3f}"]
ok = True
for w in want:
    if w not in cols:
        print(f"FAIL: {w} not in the printed row: {line}"); ok = False
if not (a[4] < r[4]):
    print(f"FAIL: the tighter reference took {r[4]} steps, not more than {a[4]}"); ok = False
# the reference replayed the first run's controls
if not (np.array_equal(a[5], r[5]) and np.array_equal(a[6], r[6])):
    print("FAIL: the reference's controls differ from the first run's"); ok = False
print("ok: printed errors match the files (draft %s %%, envelope %s %% at connection %s, gear dissipation %s %%)"
      % tuple(want) if ok else "")
sys.exit(0 if ok else 1)
PYEOF
grep -q "^The floor" "$TMP/out.txt" && pass "floor line" || bad "no floor line"
grep -q "^The run as set moved by" "$TMP/out.txt" && pass "the run as set, perturbed" || bad "no line on the run as set perturbed"

# --spread: the band over the run as set and two perturbed twins, recomputed here
"$PY" "$CA" "$SC" --haulsim "$HS" --levels 2 --spread 3 --keep "$TMP/spread" > "$TMP/sp.txt" 2>&1 \
  || { bad "--spread 3 exited non-zero"; cat "$TMP/sp.txt"; }
"$PY" - "$TMP/spread" "$TMP/sp.txt" << 'PYEOF' || fail=1
import sys, h5py
keep, out = sys.argv[1], open(sys.argv[2]).read()
drafts = [float(h5py.File(f"{keep}/{n}.h5")["summary/max_draft_force"][()]) / 1e3
          for n in ("level0", "moved", "moved2", "moved3")]
line = next((l for l in out.splitlines() if l.startswith("Spread of the run as set over 4 runs")), None)
if line is None:
    print("FAIL: no spread line over 4 runs:\n" + out); sys.exit(1)
want = f"peak draft {min(drafts):.1f} to {max(drafts):.1f} kN"
if want not in line:
    print(f"FAIL: '{want}' not in: {line}"); sys.exit(1)
print(f"ok: the spread line matches the files ({want})")
PYEOF

# --models: each model as set against its own reference, the medians recomputed here
"$PY" "$CA" "$SC" --haulsim "$HS" --levels 2 --models 3 --keep "$TMP/models" > "$TMP/mo.txt" 2>&1 \
  || { bad "--models 3 exited non-zero"; cat "$TMP/mo.txt"; }
"$PY" - "$TMP/models" "$TMP/mo.txt" << 'PYEOF' || fail=1
import sys, h5py, numpy as np
keep, out = sys.argv[1], open(sys.argv[2]).read()
def summary(n):
    with h5py.File(f"{keep}/{n}.h5") as f:
        return (float(f["summary/max_draft_force"][()]), f["train/mass"][:], f["controls/time"][:])
pairs = [("level0", "level1"), ("model1", "model1_ref"), ("model2", "model2_ref")]
errs = []
for run, ref in pairs:
    r, f = summary(run), summary(ref)
    errs.append(100 * abs(r[0] - f[0]) / f[0])
    if not np.array_equal(r[1], f[1]):
        print(f"FAIL: {run} and its reference {ref} have different masses"); sys.exit(1)
    if not np.array_equal(r[2], summary("level0")[2]):
        print(f"FAIL: {run} did not replay the first run's controls"); sys.exit(1)
m0, m1, m2 = (summary(n)[1] for n in ("level0", "model1", "model2"))
if not (np.all(m1 >= m0) and np.any(m1 > m0) and np.all(m2 >= m1) and np.any(m2 > m1)):
    print("FAIL: the models are not heavier one after the other"); sys.exit(1)
line = next((l for l in out.splitlines() if l.startswith("Over 3 models")), None)
if line is None:
    print("FAIL: no line over 3 models:\n" + out); sys.exit(1)
want = f"peak draft {np.median(errs):.3f} % ({max(errs):.3f} %)"
if want not in line:
    print(f"FAIL: '{want}' not in: {line}"); sys.exit(1)
# the median trip: each peak the median over the models, against the references' median
mt = np.median([summary(r)[0] for r, _f in pairs])
mr = np.median([summary(f)[0] for _r, f in pairs])
mline = next((l for l in out.splitlines() if l.startswith("The models' median trip against")), None)
mwant = f"peak draft {100 * abs(mt - mr) / mr:.3f} %"
if mline is None or mwant not in mline:
    print(f"FAIL: '{mwant}' not in the median trip's line: {mline}"); sys.exit(1)
if not any(l.startswith("The models' references against the first one's") for l in out.splitlines()):
    print("FAIL: no line on the models' references"); sys.exit(1)
print(f"ok: the models' line matches the files ({want})")
PYEOF

# refusals
"$PY" "$CA" "$SC" --haulsim "$HS" --models 0 > /dev/null 2> "$TMP/e6.txt"; rc=$?
[ $rc -eq 2 ] && grep -q -- "--models 0" "$TMP/e6.txt" && pass "--models 0 refused (exit 2)" \
  || { bad "--models 0: exit $rc"; cat "$TMP/e6.txt"; }
"$PY" "$CA" "$SC" --haulsim "$HS" --levels 1 > /dev/null 2> "$TMP/e1.txt"; rc=$?
[ $rc -eq 2 ] && grep -q -- "--levels 1" "$TMP/e1.txt" && pass "--levels 1 refused (exit 2)" \
  || { bad "--levels 1: exit $rc"; cat "$TMP/e1.txt"; }
"$PY" "$CA" "$SC" --haulsim "$HS" --spread 0 > /dev/null 2> "$TMP/e5.txt"; rc=$?
[ $rc -eq 2 ] && grep -q -- "--spread 0" "$TMP/e5.txt" && pass "--spread 0 refused (exit 2)" \
  || { bad "--spread 0: exit $rc"; cat "$TMP/e5.txt"; }
"$PY" "$CA" "$SC" --haulsim "$HS" --keep "$TMP/keep" > /dev/null 2> "$TMP/e2.txt"; rc=$?
[ $rc -eq 2 ] && grep -q "already exists" "$TMP/e2.txt" && pass "--keep of an existing directory refused" \
  || { bad "--keep existing: exit $rc"; cat "$TMP/e2.txt"; }
"$PY" "$CA" "$TMP/missing.toml" --haulsim "$HS" > /dev/null 2> "$TMP/e3.txt"; rc=$?
[ $rc -eq 1 ] && grep -q "missing.toml" "$TMP/e3.txt" && pass "a missing scenario: exit 1, named" \
  || { bad "missing scenario: exit $rc"; cat "$TMP/e3.txt"; }
"$PY" "$CA" "$SC" --haulsim "$HS" --set 'solver.scheme="rk4"' > /dev/null 2> "$TMP/e4.txt"; rc=$?
[ $rc -eq 1 ] && grep -q "only the adaptive Rosenbrock schemes" "$TMP/e4.txt" && pass "rk4 refused: no tolerances" \
  || { bad "rk4: exit $rc"; cat "$TMP/e4.txt"; }
exit $fail
