#!/usr/bin/env bash
# scripts/plot_trip.py on a real trip file: the DP emergency stop of
# studies/emergency_stop (short). It must write the whole figure set (Figs. 7-11 of the
# paper among them) as non-empty PNGs and exit 0; on a file that is not a trip it must
# exit non-zero naming the file.
# Usage: plot_trip_test.sh HAULSIM SOURCE_DIR
set -uo pipefail
HS=$1
SRC=$2
PY=/usr/bin/python3
if ! "$PY" -c "import h5py, matplotlib, numpy" 2>/dev/null; then
  echo "SKIP: $PY lacks h5py, matplotlib or numpy"; exit 0
fi
fail=0
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
"$HS" run "$SRC/studies/emergency_stop/dp.toml" -o "$TMP/trip.h5" -q || { echo "FAIL: run"; exit 1; }
if ! "$PY" "$SRC/scripts/plot_trip.py" "$TMP/trip.h5" -o "$TMP/fig" > "$TMP/out.txt" 2>&1; then
  echo "FAIL: plot_trip.py exited non-zero:"; cat "$TMP/out.txt"; exit 1
fi
for f in speed forces energy solver fig7_route_controls fig8a_speed fig8b_coupler_forces fig8c_accelerations \
         fig9_locomotives fig10_energy_history fig11_energy_composition; do
  p="$TMP/fig_$f.png"
  if [ -s "$p" ] && [ "$(head -c 4 "$p" | od -An -c | tr -d ' ')" = "211PNG" ]; then
    echo "ok: $f"
  else
    echo "FAIL: $p missing, empty or not a PNG"; fail=1
  fi
  grep -q "$p" "$TMP/out.txt" || { echo "FAIL: $p not listed as written"; fail=1; }
done
echo "not a trip" > "$TMP/bad.h5"
if "$PY" "$SRC/scripts/plot_trip.py" "$TMP/bad.h5" -o "$TMP/bad" > "$TMP/bad.txt" 2>&1; then
  echo "FAIL: a non-HDF5 file was accepted"; fail=1
elif grep -q "bad.h5" "$TMP/bad.txt"; then
  echo "ok: a non-HDF5 file is refused, naming it"
else
  echo "FAIL: the message does not name the file:"; cat "$TMP/bad.txt"; fail=1
fi
exit $fail
