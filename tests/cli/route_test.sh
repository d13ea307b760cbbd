#!/usr/bin/env bash
# The shipped synthetic case-study route (studies/tdeas_case/route.csv): it passes
# every constraint of scripts/make_tdeas_route.py --check (among them: every
# train-length descent within what 80 % of the four locomotives' dynamic brake holds
# at the limit there), and the generator's default command reproduces it row for row.
# Usage: route_test.sh SOURCE_DIR
set -uo pipefail
SRC=$1
PY=/usr/bin/python3
if ! "$PY" -c "import numpy" 2>/dev/null; then
  echo "SKIP: $PY has no numpy"; exit 0
fi
fail=0
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
if "$PY" "$SRC/scripts/make_tdeas_route.py" --check "$SRC/studies/tdeas_case/route.csv" > "$TMP/check.txt" 2>&1; then
  echo "ok: the shipped route passes --check"
  grep -E "total fall|dynamic brake holds" "$TMP/check.txt"
else
  echo "FAIL: the shipped route breaks a constraint:"; cat "$TMP/check.txt"; fail=1
fi
"$PY" "$SRC/scripts/make_tdeas_route.py" --output "$TMP/route.csv" > /dev/null 2>&1 || { echo "FAIL: the generator failed"; fail=1; }
# the header names the output path; the rows must agree exactly
if cmp -s <(grep -v '^#' "$TMP/route.csv") <(grep -v '^#' "$SRC/studies/tdeas_case/route.csv"); then
  echo "ok: the default command reproduces the shipped rows"
else
  echo "FAIL: regenerating gives different rows"; fail=1
fi
exit $fail
