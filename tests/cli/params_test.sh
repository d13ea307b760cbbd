#!/usr/bin/env bash
# The parameter table at the command line:
#  - `haulsim params PREFIX` lists the bindings with units, defaults and ranges;
#  - docs/parameters.md is exactly `haulsim params --markdown` (no drift);
#  - the bad studies of the parameter-table issue are refused before any run (exit 2,
#    a message naming the parameter and its allowed range, no output file), and a
#    per-connection draft share, refused at every run before, now runs.
# Usage: bash tests/cli/params_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_params.XXXXXX"); trap 'rm -rf "$D"' EXIT
cd "$D" || exit 2
fail=0
pass() { echo "PASS $1"; }
bad() { echo "FAIL $1"; fail=1; }

# --- the listing ---------------------------------------------------------------------
"$B" params draft_gears > list.txt 2> err.txt; rc=$?
[ $rc = 0 ] || bad "params draft_gears exits $rc"
grep -q '^draft_gears.<gear>.draft.preload_kN  *\[kN\]  default 200  range \[0, 5000\] kN  scopes gear, connection$' list.txt \
  && pass "params lists draft.preload_kN with unit, default, range and scopes" || { bad "preload_kN line"; cat list.txt; }
grep -q '^draft_gears.<gear>.slack_mm .*range \[0, 200\] mm' list.txt && pass "params lists slack_mm" || bad "slack_mm line"
grep -q 'vehicle_types\|air_brake' list.txt && bad "the prefix filter lets other sections through" || pass "prefix filter"
"$B" params nosuchsection > /dev/null 2> err.txt; rc=$?
[ $rc = 2 ] && grep -q "no parameter path starts with 'nosuchsection'" err.txt && pass "unknown prefix exits 2" \
  || bad "unknown prefix: rc $rc"

# --- docs/parameters.md is generated ------------------------------------------------
"$B" params --markdown > md.txt
if cmp -s md.txt "$SRC/docs/parameters.md"; then pass "docs/parameters.md equals the table"; else
  bad "docs/parameters.md differs from the table: regenerate with build/haulsim params --markdown > docs/parameters.md"
  diff md.txt "$SRC/docs/parameters.md" | head -20
fi

# --- bad studies: refused before any run --------------------------------------------
head_of() {
  cat <<EOT
scenario = "$SRC/studies/emergency_stop/dp.toml"
set = ["solver.max_time_s=30", "solver.output_interval_s=5"]
seed = 2
design = "lhs"
samples = 6
outputs = ["max_buff_force", "max_draft_force"]
EOT
}
refused() {  # refused NAME STUDY_BODY FRAGMENT...
  local name=$1 body=$2; shift 2
  { head_of; printf '%s\n' "$body"; } > "$name.toml"
  "$B" sweep "$name.toml" -o "$name.h5" > out.txt 2> err.txt; local rc=$?
  local ok=1
  [ $rc = 2 ] || { ok=0; echo "  exit $rc, not 2"; }
  for f in "$@"; do grep -qF -- "$f" err.txt || { ok=0; echo "  message lacks: $f"; }; done
  grep -q "runs (" err.txt && { ok=0; echo "  a run started"; }
  ls "$name".h5* > /dev/null 2>&1 && { ok=0; echo "  left an output file"; }
  if [ $ok = 1 ]; then pass "$name is refused before any run"; else bad "$name"; cat err.txt; fi
}
refused negative_mass '[[parameter]]
path = "vehicle_types.C80.mass_t"
per = "vehicle"
distribution = "normal"
mean = 100.0
std = 30.0' "negative_mass.toml:7: parameter[1] vehicle_types.C80.mass_t" "(0, 1000] t" "truncated_normal"
refused negative_mass_uniform '[[parameter]]
path = "vehicle_types.C80.mass_t"
per = "vehicle"
min = -20.0
max = 120.0' "parameter[1] vehicle_types.C80.mass_t" "min = -20 is not allowed" "(0, 1000] t"
refused negative_slack '[[parameter]]
name = "slack"
path = "draft_gears.MT2.slack_mm"
min = -5.0
max = 25.0' "negative_slack.toml:7: parameter[1] (slack) draft_gears.MT2.slack_mm" "min = -5 is not allowed" "[0, 200] mm"
refused draft_share_out_of_range '[[parameter]]
path = "draft_gears.MT2.slack_draft_fraction"
per = "connection"
min = 0.2
max = 1.3' "parameter[1] draft_gears.MT2.slack_draft_fraction" "max = 1.3 is not allowed" "[0, 1]"
refused unknown_key '[[parameter]]
path = "draft_gears.MT2.slak_mm"
min = 5.0
max = 25.0' "draft_gears.MT2.slak_mm is not a parameter" "slack_mm"

# --- a per-connection draft share runs, each connection split by its own share ------
{ head_of; cat <<'EOT'
[[parameter]]
path = "draft_gears.MT2.slack_draft_fraction"
per = "connection"
min = 0.1
max = 0.9
EOT
} > share.toml
"$B" sweep share.toml -o share.h5 -q --threads 2 2> err.txt; rc=$?
if [ $rc = 0 ]; then pass "per-connection slack_draft_fraction runs"; else bad "per-connection share exits $rc"; cat err.txt; fi
/usr/bin/python3 - <<'PY' && pass "per-connection shares: every run done, means inside (0.1, 0.9), runs differ" || bad "per-connection share results"
import h5py, numpy as np, sys
f = h5py.File("share.h5", "r")
st = f["runs/status"][:]
d = f["design/values"][:, 0]
b = f["results/max_buff_force"][:]
ok = (st == 1).all() and ((d > 0.1) & (d < 0.9)).all() and np.unique(b).size == b.size
print("status", st, "means", d, "buff", b)
sys.exit(0 if ok else 1)
PY
exit $fail
