#!/usr/bin/env bash
# scripts/report.py on a small trip, sweep and calibration file:
#  - it exits 0 and writes DIR/index.html;
#  - every <img> of the page is a PNG in DIR, and every PNG in DIR is on the page;
#  - the page uses nothing outside DIR (no http(s):// or absolute file references);
#  - in headless Chromium (if installed: scripts/setup.sh installs it), the page renders
#    to a screenshot, every image loads (naturalWidth > 0) and the console shows no error.
#  - a file that is not a haulsim file exits 2 with a message naming it.
# Skips (exit 77) when /usr/bin/python3 has no h5py, numpy or matplotlib.
# Usage: bash tests/cli/report_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
PY=/usr/bin/python3
if ! "$PY" -c "import h5py, numpy, matplotlib" 2> /dev/null; then
  echo "SKIP: $PY lacks h5py, numpy or matplotlib (Debian python3-h5py python3-numpy python3-matplotlib)"
  exit 77
fi
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_report.XXXXXX"); trap 'rm -rf "$D"' EXIT
cd "$D" || exit 2
fail=0
pass() { echo "PASS $1"; }
bad() { echo "FAIL $1"; fail=1; }

# --- three small files --------------------------------------------------------------------
"$B" run "$SRC/studies/emergency_stop/dp.toml" -o trip.h5 -q --set solver.output_interval_s=0.5 2> run.err \
  || { bad "trip run"; cat run.err; }
"$B" sweep "$SRC/studies/quickstart/sweep.toml" -o sweep.h5 -q --threads 2 --set samples=6 \
  --set histories.first=0 --set histories.worst=1 2> sweep.err || { bad "sweep"; cat sweep.err; }
sed -e 's/^starts = .*/starts = 1/' -e 's/^max_iterations = .*/max_iterations = 3/' \
    -e "s#\"\.\./\.\./data/measured/brake_rig_synthetic\"#\"$SRC/data/measured/brake_rig_synthetic\"#" \
    -e "s#\"\.\./brake_rig/full_service.toml\"#\"$SRC/studies/brake_rig/full_service.toml\"#" \
    "$SRC/studies/calibration/air_brake.toml" > ab_short.toml
"$B" calibrate ab_short.toml -o cal.h5 -q --threads 2 > cal.txt 2> cal.err || { bad "calibration"; cat cal.err; }

CHROME=""
for c in chromium chromium-browser google-chrome; do command -v "$c" > /dev/null && { CHROME=$c; break; }; done
[ -n "$CHROME" ] || echo "note: no chromium on PATH (scripts/setup.sh installs it): the rendering checks are skipped"

check_report() {  # name file kind figure...
  local name=$1 file=$2 kind=$3; shift 3
  "$PY" "$SRC/scripts/report.py" "$file" -o "$name/" > "$name.txt" 2> "$name.err"; local rc=$?
  [ $rc = 0 ] && grep -q "^$kind report: $name/index.html" "$name.txt" && pass "$name: report.py exits 0 ($kind)" \
    || { bad "$name: report.py exits $rc"; cat "$name.err" "$name.txt"; return; }
  [ -s "$name/index.html" ] || { bad "$name: no index.html"; return; }
  # images on the page <-> PNGs in the directory
  grep -o '<img src="[^"]*"' "$name/index.html" | sed 's/<img src="//; s/"$//' | sort > "$name.imgs"
  (cd "$name" && ls -1 *.png) | sort > "$name.pngs"
  if [ -s "$name.imgs" ] && cmp -s "$name.imgs" "$name.pngs"; then
    pass "$name: the page shows each of its $(wc -l < "$name.pngs") PNGs, and only those"
  else
    bad "$name: images and PNGs differ"; diff "$name.imgs" "$name.pngs"
  fi
  local ok=1
  while read -r png; do
    [ "$(head -c 8 "$name/$png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || { ok=0; echo "  not a PNG: $png"; }
  done < "$name.pngs"
  [ $ok = 1 ] && pass "$name: every figure is a PNG" || bad "$name: a figure is not a PNG"
  for fig in "$@"; do
    grep -qx "$fig" "$name.pngs" && pass "$name: has $fig" || bad "$name: no $fig"
  done
  grep -Eq '(src|href)="(https?:|file:|/)' "$name/index.html" && bad "$name: the page refers outside its directory" \
    || pass "$name: self-contained (relative references only)"
  [ -n "$CHROME" ] || return
  # headless rendering: a copy of the page that counts its broken images once loaded
  sed 's#</body>#<script>window.addEventListener("load", function () { var bad = 0; for (const i of document.images) { if (!i.complete || i.naturalWidth === 0) bad++; } document.body.setAttribute("data-broken", String(bad)); document.body.setAttribute("data-images", String(document.images.length)); });</script></body>#' \
    "$name/index.html" > "$name/check.html"
  timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --hide-scrollbars --allow-file-access-from-files \
    --virtual-time-budget=10000 --enable-logging=stderr --v=0 --dump-dom "file://$D/$name/check.html" \
    > "$name.dom" 2> "$name.chrome"
  local n_img
  n_img=$(wc -l < "$name.imgs")
  grep -q "data-broken=\"0\" data-images=\"$n_img\"" "$name.dom" && pass "$name: Chromium loads all $n_img images" \
    || { bad "$name: broken images in Chromium"; grep -o 'data-broken="[0-9]*" data-images="[0-9]*"' "$name.dom"; }
  grep -q "CONSOLE" "$name.chrome" && { bad "$name: console messages"; grep CONSOLE "$name.chrome"; } \
    || pass "$name: no console errors"
  rm -f "$name/check.html"
  timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1300,2400 \
    --screenshot="$D/$name.screenshot.png" "file://$D/$name/index.html" > /dev/null 2>&1
  [ "$(head -c 8 "$name.screenshot.png" 2> /dev/null | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] \
    && [ "$(stat -c %s "$name.screenshot.png")" -gt 20000 ] && pass "$name: Chromium screenshot" \
    || bad "$name: no screenshot"
}

check_report trip_report trip.h5 trip speed.png forces.png accelerations.png brakes.png energy.png solver.png
grep -q "Energy ledger" trip_report/index.html && pass "trip: energy table" || bad "trip: no energy table"
check_report sweep_report sweep.h5 sweep histograms.png correlation.png scatter.png layouts.png exceedance.png
grep -q "Kruskal-Wallis" sweep_report/index.html && pass "sweep: the layout test" || bad "sweep: no Kruskal-Wallis table"
grep -q "Worst runs" sweep_report/index.html && ls sweep_report/run*_forces.png > /dev/null 2>&1 \
  && pass "sweep: the kept history of the worst run" || bad "sweep: no worst-run histories"
check_report cal_report cal.h5 calibration pressures.png residuals.png
grep -q "value ± 1 standard error" cal_report/index.html && pass "calibration: parameter table" \
  || bad "calibration: no parameter table"

# --- bad input --------------------------------------------------------------------------
printf 'not hdf5\n' > junk.h5
"$PY" "$SRC/scripts/report.py" junk.h5 -o junk/ > /dev/null 2> junk.err; rc=$?
[ $rc = 2 ] && grep -q "junk.h5: not an HDF5 file" junk.err && pass "a non-HDF5 file exits 2 naming it" \
  || { bad "junk: rc $rc"; cat junk.err; }
"$PY" "$SRC/scripts/report.py" nosuch.h5 -o x/ > /dev/null 2> nosuch.err; rc=$?
[ $rc = 2 ] && grep -q "file not found: nosuch.h5" nosuch.err && pass "a missing file exits 2" || bad "nosuch: rc $rc"

exit $fail
