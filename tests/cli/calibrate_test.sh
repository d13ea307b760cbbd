#!/usr/bin/env bash
# haulsim calibrate end to end on the shipped synthetic campaigns:
#  - the air-brake calibration fits, reports values with uncertainties and fit and
#    hold-out errors, writes FIT.h5 (units on every dataset) and FIT.params.toml;
#    the hold-out error is bounded;
#  - a short draft-gear calibration writes a params file that an impact scenario
#    includes and runs;
#  - a study that draws from the calibration runs as a sweep;
#  - bad calibration files and bad measured data fail with exit 2 and a message that
#    names the file, the line and the key or channel, and write nothing.
# Usage: bash tests/cli/calibrate_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_calibrate.XXXXXX"); trap 'rm -rf "$D"' EXIT
cd "$D" || exit 2
fail=0
pass() { echo "PASS $1"; }
bad() { echo "FAIL $1"; fail=1; }

# --- the air brake ---------------------------------------------------------------------
"$B" calibrate "$SRC/studies/calibration/air_brake.toml" -o ab.h5 --threads 2 > ab.txt 2> ab.err; rc=$?
[ $rc = 0 ] && pass "air-brake calibration exits 0" || { bad "air-brake calibration exits $rc"; cat ab.err; }
[ -f ab.h5 ] && [ -f ab.params.toml ] && pass "writes ab.h5 and ab.params.toml" || bad "outputs missing"
grep -q "std error" ab.txt && grep -q "held out" ab.txt && grep -q "Solver Summary" ab.txt \
  && pass "the report has uncertainties, hold-out errors and the solver summary" || { bad "report"; head -40 ab.txt; }
/usr/bin/python3 - <<'PY' && pass "FIT.h5: units everywhere, fit and hold-out errors bounded" || bad "FIT.h5 contents"
import h5py, numpy as np, sys
f = h5py.File("ab.h5", "r")
missing = []
f.visititems(lambda n, o: missing.append(n) if isinstance(o, h5py.Dataset) and "units" not in o.attrs else None)
ok = not missing and f.attrs["kind"] == "calibration" and "Solver Summary" in f.attrs["solver_summary"]
se = f["parameters/std_error"][:]
ok &= bool(np.isfinite(se).all())
for t in f["tests"]:
    g = f["tests"][t]
    nrmse = g["metrics/nrmse"][:]
    bound = 0.05 if g.attrs["role"] == "fit" else 0.20   # hold-out: a 100 kPa service predicted from 170 kPa fits
    print(t, g.attrs["role"], np.round(nrmse, 4), "bound", bound)
    ok &= bool((nrmse < bound).all())
print("datasets without units:", missing)
sys.exit(0 if ok else 1)
PY
cat > rig_fitted.toml <<EOT
include = ["$SRC/studies/brake_rig/full_service.toml", "ab.params.toml"]
[route]
file = "$SRC/studies/brake_rig/rig.csv"
[driving]
schedule_file = "$SRC/studies/brake_rig/full_service.schedule.csv"
[solver]
max_time_s = 20.0
EOT
"$B" run rig_fitted.toml -o rig.h5 -q 2> run.err && pass "a rig scenario including ab.params.toml runs" || { bad "rig with params"; cat run.err; }

# --- a short draft-gear calibration ---------------------------------------------------
sed -e 's/^starts = .*/starts = 2/' -e 's/^max_iterations = .*/max_iterations = 8/' \
    -e "s#\"\.\./\.\./data/measured/impact_synthetic\"#\"$SRC/data/measured/impact_synthetic\"#" \
    -e "s#\"\.\./impact/impact_5kmh.toml\"#\"$SRC/studies/impact/impact_5kmh.toml\"#" \
    "$SRC/studies/calibration/draft_gear.toml" > dg_short.toml
"$B" calibrate dg_short.toml -o dg.h5 -q --threads 2 > dg.txt 2> dg.err; rc=$?
[ $rc = 0 ] && [ -f dg.params.toml ] && pass "short draft-gear calibration writes dg.params.toml" || { bad "dg exits $rc"; cat dg.err; }
grep -q "impact_7kmh .*held out" dg.txt && pass "the 7 km/h impact is reported as held out" || bad "dg hold-out line"
cat > impact_fitted.toml <<EOT
include = ["$SRC/studies/impact/impact_7kmh.toml", "dg.params.toml"]
[route]
file = "$SRC/studies/impact/tangent.csv"
EOT
"$B" run impact_fitted.toml -o imp.h5 -q 2> run.err && pass "an impact scenario including dg.params.toml runs" || { bad "impact with params"; cat run.err; }

# --- a sweep drawing from the calibration ---------------------------------------------
cat > drawn.toml <<EOT
scenario = "$SRC/studies/emergency_stop/dp.toml"
set = ["solver.max_time_s=40", "solver.output_interval_s=5"]
seed = 4
design = "lhs"
samples = 4
outputs = ["max_buff_force", "max_draft_force", "max_cylinder_pressure"]
[[calibration]]
file = "ab.h5"
EOT
"$B" sweep drawn.toml -o drawn.h5 -q --threads 2 2> sw.err; rc=$?
[ $rc = 0 ] && pass "a study drawing from ab.h5 runs as a sweep" || { bad "drawn sweep exits $rc"; cat sw.err; }
/usr/bin/python3 - <<'PY' && pass "the drawn columns are the fitted values, inside their bounds" || bad "drawn design"
import h5py, numpy as np, sys
s = h5py.File("drawn.h5", "r"); c = h5py.File("ab.h5", "r")
names = [n.decode() if isinstance(n, bytes) else n for n in s["design/values"].attrs["names"]]
fit = [n.decode() if isinstance(n, bytes) else n for n in c["parameters/name"][:]]
v = s["design/values"][:]
ok = names == fit and (s["runs/status"][:] == 1).all()
ok &= bool(((v >= c["parameters/min"][:]) & (v <= c["parameters/max"][:])).all())
print(names, v.shape)
sys.exit(0 if ok else 1)
PY

# --- bad input ----------------------------------------------------------------------------
refused() {  # refused NAME FILE OUT FRAGMENT...
  local name=$1 file=$2 out=$3; shift 3
  "$B" calibrate "$file" -o "$out" > /dev/null 2> err.txt; local rc=$?
  local ok=1
  [ $rc = 2 ] || { ok=0; echo "  exit $rc, not 2"; }
  for f in "$@"; do grep -qF -- "$f" err.txt || { ok=0; echo "  message lacks: $f"; }; done
  ls "$out"* > /dev/null 2>&1 && { ok=0; echo "  left an output"; }
  if [ $ok = 1 ]; then pass "$name"; else bad "$name"; cat err.txt; fi
}
base_cal() {  # an air-brake calibration over a campaign folder, with one parameter block
  cat <<EOT
model = "air_brake"
campaign = "$1"
scenario = "$SRC/studies/brake_rig/full_service.toml"
fit = ["rig_full_service"]
[[parameter]]
path = "air_brake.f2_scale"
EOT
}
{ base_cal "$SRC/data/measured/brake_rig_synthetic"; printf 'start = 1.0\nmin = 1.5\nmax = 0.5\n'; } > minmax.toml
refused "bounds with min >= max" minmax.toml x1.h5 "minmax.toml:8: parameter[1]" "min = 1.5 is not below max = 0.5"
{ base_cal "$SRC/data/measured/brake_rig_synthetic"; printf 'start = 3.0\nmin = 0.5\nmax = 1.5\n'; } > start.toml
refused "a start value outside its bounds" start.toml x2.h5 "start.toml:5:" "start = 3 is outside its bounds [0.5, 1.5]"
{ base_cal "$SRC/data/measured/brake_rig_synthetic"; printf 'start = 1.0\nmax = 500.0\n'; } > range.toml
refused "a bound outside the parameter table" range.toml x3.h5 "range.toml:5:" "must be in (0, 100]"
sed 's/^fit = .*/fit = ["rig_nosuch"]/' minmax.toml | sed 's/min = 1.5/min = 0.5/; s/max = 0.5/max = 1.5/' > unknown.toml
refused "an unknown test" unknown.toml x4.h5 "has no test \"rig_nosuch\"" "rig_full_service"

# measured data: copy the rig campaign and damage it
mkdir camp && cp "$SRC"/data/measured/brake_rig_synthetic/* camp/
line=$(grep -n '^10.00,' camp/rig_full_service.csv | cut -d: -f1)
sed -i "${line}s/^10.00,/9.00,/" camp/rig_full_service.csv
{ base_cal "$D/camp"; printf 'start = 1.0\nmin = 0.5\nmax = 1.5\n'; } > dmg.toml
refused "time that does not increase" dmg.toml x5.h5 "rig_full_service.csv:$line" "time"
cp "$SRC"/data/measured/brake_rig_synthetic/rig_full_service.csv camp/
sed -i "${line}s/,\([0-9.]*\)\$/,nan/" camp/rig_full_service.csv
refused "a NaN" dmg.toml x6.h5 "rig_full_service.csv:$line" "p_car_120"
cp "$SRC"/data/measured/brake_rig_synthetic/rig_full_service.csv camp/
sed -i 's/^unit = "kPa"/unit = "bar"/' camp/rig_full_service.toml
refused "a unit that contradicts the header" dmg.toml x7.h5 "rig_full_service" "bar"
cp "$SRC"/data/measured/brake_rig_synthetic/rig_full_service.toml camp/
sed -i 's/^column = "p_car_30_kPa"/column = "p_car_31_kPa"/' camp/rig_full_service.toml
refused "a missing channel" dmg.toml x8.h5 "rig_full_service.toml:" "p_car_31_kPa"
cp "$SRC"/data/measured/brake_rig_synthetic/rig_full_service.toml camp/
head -n 502 "$SRC"/data/measured/brake_rig_synthetic/rig_full_service.csv > camp/rig_full_service.csv
refused "a test shorter than the simulated event" dmg.toml x9.h5 "rig_full_service.toml" "shorter than the simulated event"
exit $fail
