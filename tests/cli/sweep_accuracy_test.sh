#!/usr/bin/env bash
# scripts/sweep_accuracy.py on a small study: its table, recomputed here from the sweep
# files it keeps, the draws (which must move the runs), and the refusals.
# Usage: sweep_accuracy_test.sh HAULSIM SOURCE_DIR
set -uo pipefail
source "$(dirname "$0")/lib.sh"
cli_setup "$1" "$2" h5py numpy
SA="$SRC/scripts/sweep_accuracy.py"
mkdir -p "$TMP/build" && ln -s "$(readlink -f "$HS")" "$TMP/build/haulsim"
cat > "$TMP/study.toml" << TOML
scenario = "$SRC/studies/emergency_stop/dp.toml"
set = ["solver.max_time_s=12", "solver.output_interval_s=1"]
seed = 3
design = "lhs"
samples = 6
outputs = ["max_buff_force", "max_draft_force"]
[[parameter]]
path = "draft_gears.MT2.slack_mm"
min = 5.0
max = 25.0
TOML

"$PY" "$SA" "$TMP/build" "$TMP/study.toml" --draws 2 --settings 4:4e-4 --reference 1:1e-4 --threads 1 \
  --keep "$TMP/keep" > "$TMP/out.txt" 2> "$TMP/err.txt"
rc=$?
[ $rc -eq 0 ] && pass "exit 0" || { bad "exit $rc"; cat "$TMP/out.txt" "$TMP/err.txt"; exit 1; }
cat "$TMP/out.txt"
"$PY" - "$TMP/out.txt" "$TMP/keep" << 'PYEOF' || fail=1
import re, sys
import h5py, numpy as np
out, keep = open(sys.argv[1]).read(), sys.argv[2]
ok = True
def res(name, o):
    with h5py.File(f"{keep}/{name}.h5", "r") as f:
        return f["results"][o][:]
for o in ("max_buff_force", "max_draft_force"):
    e = np.concatenate([np.abs(res(f"s_4_0.0004_{k}", o) - res(f"s_1_0.0001_{k}", o)) / np.abs(res(f"s_1_0.0001_{k}", o))
                        for k in range(2)])
    want = f"{100 * np.median(e):6.2f}% {100 * np.percentile(e, 90):6.2f}% {100 * e.max():6.1f}%"
    row = re.search(rf"^{o}\s+4\s+0\.0004 \| (.*)$", out, re.M)
    if not row or not row.group(1).startswith(want):
        print(f"FAIL: {o} row {row.group(0) if row else None!r}: expected it to start with {want!r}"); ok = False
    # the sweep's statistics: the worst draw's error of the runs' median
    s50 = max(abs(np.median(res(f"s_4_0.0004_{k}", o)) / np.median(res(f"s_1_0.0001_{k}", o)) - 1) for k in range(2))
    if row and f"| {100 * s50:7.2f}%" not in row.group(1):
        print(f"FAIL: {o}: the median statistic's error {100 * s50:.2f} % is not in {row.group(1)!r}"); ok = False
    if not re.search(rf"^{o}\s+floor: the references \|", out, re.M):
        print(f"FAIL: no floor line for {o}"); ok = False
# draw 1 moved the runs (the C80 wagons 1e-5 heavier), but only a little
a, b = res("s_1_0.0001_0", "max_buff_force"), res("s_1_0.0001_1", "max_buff_force")
if np.array_equal(a, b):
    print("FAIL: the references' two draws are the same to the bit: the draw changed nothing"); ok = False
if np.median(np.abs(a - b) / np.abs(a)) > 0.05:
    print("FAIL: the draws moved the median run by more than 5 %"); ok = False
print("ok: the rows match the kept sweep files, and the draws differ" if ok else "")
sys.exit(0 if ok else 1)
PYEOF

# refusals: non-zero exit, naming what is wrong
"$PY" "$SA" "$TMP/build" "$TMP/study.toml" --draws 1 > /dev/null 2> "$TMP/e1.txt"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--draws" "$TMP/e1.txt" && pass "--draws 1 refused (exit $rc)" \
  || { bad "--draws 1: exit $rc"; cat "$TMP/e1.txt"; }
"$PY" "$SA" "$TMP/build" "$TMP/study.toml" --settings 4:x > /dev/null 2> "$TMP/e2.txt"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--settings '4:x'" "$TMP/e2.txt" && pass "--settings 4:x refused (exit $rc)" \
  || { bad "--settings 4:x: exit $rc"; cat "$TMP/e2.txt"; }
"$PY" "$SA" "$TMP/build" "$TMP/nosuch.toml" > /dev/null 2> "$TMP/e3.txt"; rc=$?
[ $rc -ne 0 ] && grep -q "nosuch.toml" "$TMP/e3.txt" && pass "a missing study refused (exit $rc)" \
  || { bad "missing study: exit $rc"; cat "$TMP/e3.txt"; }
"$PY" "$SA" "$TMP/build" "$TMP/study.toml" --keep "$TMP/keep" > /dev/null 2> "$TMP/e4.txt"; rc=$?
[ $rc -ne 0 ] && grep -q "already exists" "$TMP/e4.txt" && pass "--keep of an existing directory refused" \
  || { bad "--keep existing: exit $rc"; cat "$TMP/e4.txt"; }
exit $fail
