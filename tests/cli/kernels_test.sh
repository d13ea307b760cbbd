#!/usr/bin/env bash
# HAULSIM_KERNELS=scalar (the connections one by one, as on a processor without AVX2)
# must give the same trip file as the default to the bit: every dataset of the DP
# emergency stop (air brake on) and of a 120 s segment of the case-study trip (no air
# brake forces, so the vectorised resistance pass runs), except the wall-clock and
# provenance attributes. (On a processor without AVX2 both runs take the scalar code.)
# Usage: kernels_test.sh HAULSIM SOURCE_DIR
set -uo pipefail
source "$(dirname "$0")/lib.sh"
cli_setup "$1" "$2" h5py numpy
cases=("emergency_stop/dp.toml" "tdeas_case/trip.toml --set solver.max_time_s=120")
for k in "${!cases[@]}"; do
  read -r -a args <<< "${cases[$k]}"
  scenario="$SRC/studies/${args[0]}"
  extra=("${args[@]:1}")
  "$HS" run "$scenario" "${extra[@]}" -o "$TMP/auto$k.h5" -q || { echo "FAIL: run ${cases[$k]}"; exit 1; }
  HAULSIM_KERNELS=scalar "$HS" run "$scenario" "${extra[@]}" -o "$TMP/scalar$k.h5" -q ||
    { echo "FAIL: HAULSIM_KERNELS=scalar run ${cases[$k]}"; exit 1; }
  if "$PY" - "$TMP/auto$k.h5" "$TMP/scalar$k.h5" <<'PYEOF'
import sys
import h5py
import numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
bad, n = [], [0]
def visit(name, obj):
    if not isinstance(obj, h5py.Dataset) or "wall" in name:
        return
    n[0] += 1
    if name not in b:
        bad.append(name + " missing")
        return
    x, y = obj[()], b[name][()]
    same = (x.shape == y.shape and np.array_equal(x.view(np.uint8) if x.dtype.kind == "f" else x,
                                                   y.view(np.uint8) if y.dtype.kind == "f" else y)
            if isinstance(x, np.ndarray) else x == y)
    if not same:
        bad.append(name)
a.visititems(visit)
if n[0] < 20:
    print(f"only {n[0]} datasets compared"); sys.exit(1)
if bad:
    print("differ: " + ", ".join(bad[:10])); sys.exit(1)
print(f"{n[0]} datasets identical to the bit")
PYEOF
  then echo "ok: ${cases[$k]}"; else echo "FAIL: ${cases[$k]}"; fail=1; fi
done
exit $fail
