#!/usr/bin/env bash
# Bad input must fail cleanly: `haulsim run BAD.toml -o OUT.h5` exits non-zero (and is
# not killed by a signal), says on stderr what is wrong and where (file and line or
# --set, key, the bad value or what is allowed), leaves neither OUT.h5 nor
# OUT.h5.partial behind, and leaves a pre-existing OUT.h5 untouched byte for byte.
#
# Usage: bash tests/cli/bad_input_test.sh BUILD/haulsim SOURCE_DIR
#
# Each case runs in its own temporary directory holding copies of studies/impact and
# data/vehicles with the source tree's relative layout, so the scenarios' relative
# paths (include, route file) work. Each case is run twice: once with no OUT.h5 (none
# may appear) and once over a dummy OUT.h5 (it must not change). One line per case,
# PASS or FAIL; the exit status is non-zero if any case failed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 HAULSIM SOURCE_DIR" >&2
  exit 2
fi
HAULSIM=$(realpath "$1")
SRC=$(realpath "$2")
if [ ! -x "$HAULSIM" ]; then
  echo "$0: not an executable: $HAULSIM" >&2
  exit 2
fi
for p in studies/impact/impact_5kmh.toml studies/impact/tangent.csv data/vehicles/chinese_heavy_haul.toml; do
  if [ ! -f "$SRC/$p" ]; then
    echo "$0: missing $SRC/$p" >&2
    exit 2
  fi
done

ROOT=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_bad_input.XXXXXX")
trap 'rm -rf "$ROOT"' EXIT

BASE=studies/impact/impact_5kmh.toml   # the scenario the bad ones are made from
LIB=data/vehicles/chinese_heavy_haul.toml
failures=0

# new_case: a fresh temp dir with the copies; cd into it.
new_case() {
  CASE_DIR=$(mktemp -d "$ROOT/case.XXXXXX")
  mkdir -p "$CASE_DIR/studies" "$CASE_DIR/data"
  cp -r "$SRC/studies/impact" "$CASE_DIR/studies/"
  cp -r "$SRC/data/vehicles" "$CASE_DIR/data/"
  cd "$CASE_DIR" || exit 2
}

# line_of FILE REGEX [NTH]: line number of the NTH (default 1st) line matching REGEX.
line_of() {
  local n
  n=$(grep -n -E -- "$2" "$1" | sed -n "${3:-1}p" | cut -d: -f1)
  if [ -z "$n" ]; then
    echo "line_of: no line matching '$2' in $1" >&2
    echo 0
  else
    echo "$n"
  fi
}

# check NAME: runs  haulsim run "${ARGS[@]}" -o "$OUT"  and checks the result against
# FRAGS (fixed strings that stderr must contain). OUT defaults to out.h5; PREEXIST=0
# skips the run over a pre-existing OUT.h5 (when its directory cannot exist).
check() {
  local name=$1 out=${OUT:-out.h5} preexist=${PREEXIST:-1}
  local reasons=() pass rc f
  local dummy="dummy trip file of case $name: must survive byte for byte"
  local rounds=(fresh)
  [ "$preexist" = 1 ] && rounds+=(existing)
  for pass in "${rounds[@]}"; do
    rm -f "$out" "$out.partial" stderr.txt stdout.txt
    if [ "$pass" = existing ]; then
      printf '%s\n' "$dummy" > "$out"
      cp "$out" expected_out.bin
    fi
    timeout 120 "$HAULSIM" run "${ARGS[@]}" -o "$out" -q > stdout.txt 2> stderr.txt
    rc=$?
    if [ "$rc" -eq 0 ]; then
      reasons+=("[$pass] exit status 0, expected non-zero")
    elif [ "$rc" -eq 124 ]; then
      reasons+=("[$pass] timed out")
    elif [ "$rc" -ge 128 ]; then
      reasons+=("[$pass] exit status $rc: killed by a signal (crash?)")
    fi
    if [ ! -s stderr.txt ]; then
      reasons+=("[$pass] nothing on stderr")
    fi
    if grep -q -E 'terminate called|Assertion|Segmentation|Aborted' stderr.txt; then
      reasons+=("[$pass] stderr shows a crash, not a clean error")
    fi
    for f in "${FRAGS[@]}"; do
      if ! grep -q -F -- "$f" stderr.txt; then
        reasons+=("[$pass] stderr lacks: $f")
      fi
    done
    if [ -e "$out.partial" ]; then
      reasons+=("[$pass] $out.partial was left behind")
    fi
    if [ "$pass" = fresh ]; then
      if [ -e "$out" ]; then
        reasons+=("[$pass] $out was written")
      fi
    else
      if [ ! -f "$out" ]; then
        reasons+=("[$pass] the pre-existing $out was removed")
      elif ! cmp -s "$out" expected_out.bin; then
        reasons+=("[$pass] the pre-existing $out was changed")
      fi
    fi
  done
  if [ ${#reasons[@]} -eq 0 ]; then
    echo "PASS $name"
  else
    echo "FAIL $name"
    for f in "${reasons[@]}"; do echo "    $f"; done
    echo "    command: haulsim run ${ARGS[*]} -o $out -q   (exit $rc)"
    sed 's/^/    stderr: /' stderr.txt
    failures=$((failures + 1))
  fi
  cd "$ROOT" || exit 2
  unset OUT PREEXIST
}

# --- unknown keys --------------------------------------------------------------------

# an extra, misspelt key in [solver]
new_case
sed 's/^step_s = \(.*\)$/step_s = \1\nstepp_s = 0.001/' "$BASE" > studies/impact/bad_key.toml
L=$(line_of studies/impact/bad_key.toml '^stepp_s')
ARGS=(studies/impact/bad_key.toml)
FRAGS=("studies/impact/bad_key.toml:$L:" "unknown key" "solver.stepp_s" "step_s")
check unknown_key_extra

# the realistic typo: step_s misspelt, so step_s takes its default. The message must be
# about the misspelt key, not about a value checked against the defaulted step_s.
new_case
sed 's/^step_s = /stepp_s = /' "$BASE" > studies/impact/bad_key.toml
L=$(line_of studies/impact/bad_key.toml '^stepp_s')
ARGS=(studies/impact/bad_key.toml)
FRAGS=("studies/impact/bad_key.toml:$L:" "unknown key" "solver.stepp_s")
check unknown_key_typo

new_case
ARGS=("$BASE" --set solver.stepp_s=0.001)
FRAGS=("--set" "unknown key" "solver.stepp_s")
check unknown_key_set

# --- negative mass -------------------------------------------------------------------

new_case
ARGS=("$BASE" --set vehicle_types.C70.mass_t=-5)
FRAGS=("--set" "vehicle_types.C70.mass_t" "-5" "must be in")
check negative_mass_set

# in the scenario file (overriding the included library's value)
new_case
{ cat "$BASE"; printf '\n[vehicle_types.C70]\nmass_t = -5\n'; } > studies/impact/bad_mass.toml
L=$(line_of studies/impact/bad_mass.toml '^mass_t = -5')
ARGS=(studies/impact/bad_mass.toml)
FRAGS=("studies/impact/bad_mass.toml:$L:" "vehicle_types.C70.mass_t" "-5" "must be in")
check negative_mass_scenario_file

# in the included vehicle library
new_case
awk '/^\[vehicle_types\.C70\]/ {s = 1} /^\[/ && !/^\[vehicle_types\.C70\]/ {s = 0}
     s && /^mass_t = / {$0 = "mass_t = -5"} {print}' "$SRC/$LIB" > "$LIB"
L=$(line_of "$LIB" '^mass_t = -5')
ARGS=("$BASE")
FRAGS=("chinese_heavy_haul.toml:$L:" "vehicle_types.C70.mass_t" "-5" "must be in")
check negative_mass_library_file

# --- missing files -------------------------------------------------------------------

new_case
sed 's/^file = "tangent.csv"/file = "nosuch_route.csv"/' "$BASE" > studies/impact/bad_route.toml
L=$(line_of studies/impact/bad_route.toml '^file = ')
ARGS=(studies/impact/bad_route.toml)
FRAGS=("studies/impact/bad_route.toml:$L:" "route.file" "nosuch_route.csv" "not found")
check missing_route_file

new_case
sed 's#chinese_heavy_haul.toml#nosuch_library.toml#' "$BASE" > studies/impact/bad_include.toml
L=$(line_of studies/impact/bad_include.toml '^include')
ARGS=(studies/impact/bad_include.toml)
FRAGS=("studies/impact/bad_include.toml:$L:" "include" "nosuch_library.toml" "not found")
check missing_include_file

new_case
ARGS=(studies/impact/nosuch_scenario.toml)
FRAGS=("nosuch_scenario.toml" "cannot open")
check missing_scenario_file

# --- layout --------------------------------------------------------------------------

new_case
ARGS=("$BASE" --set 'consist.layout=2*C70+')
FRAGS=("--set" "layout" "2*C70+" "column 7")
check layout_trailing_plus_set

new_case
sed 's/^layout = .*/layout = "2**C70"/' "$BASE" > studies/impact/bad_layout.toml
L=$(line_of studies/impact/bad_layout.toml '^layout = ')
ARGS=(studies/impact/bad_layout.toml)
FRAGS=("studies/impact/bad_layout.toml:$L:" "consist.layout" "2**C70" "column 3")
check layout_double_star_file

new_case
sed 's/^layout = .*/layout = "C70+X99"/' "$BASE" > studies/impact/bad_type.toml
L=$(line_of studies/impact/bad_type.toml '^layout = ')
ARGS=(studies/impact/bad_type.toml)
FRAGS=("studies/impact/bad_type.toml:$L:" "consist.layout" "unknown vehicle type" "X99" "C70")
check unknown_vehicle_type_file

new_case
ARGS=("$BASE" --set 'consist.layout=2*C71')
FRAGS=("--set" "consist.layout" "unknown vehicle type" "C71" "C70")
check unknown_vehicle_type_set

# --- route CSV -----------------------------------------------------------------------

new_case
printf 'position_m,elevation_m,curve_radius_m,speed_limit_kmh\n0,0,0,20\n250,0,0,20\n250,0,0,20\n500,0,0,20\n' \
  > studies/impact/repeated.csv
sed 's/^file = "tangent.csv"/file = "repeated.csv"/' "$BASE" > studies/impact/bad_csv.toml
L=$(line_of studies/impact/repeated.csv '^250,' 2)
ARGS=(studies/impact/bad_csv.toml)
FRAGS=("repeated.csv:$L:" "increase" "250")
check route_repeated_position

new_case
printf 'position_m,elevation_m,curve_radius_m,speed_limit_kmh\n0,0,0,20\n300,0,0,20\n200,0,0,20\n500,0,0,20\n' \
  > studies/impact/decreasing.csv
sed 's/^file = "tangent.csv"/file = "decreasing.csv"/' "$BASE" > studies/impact/bad_csv.toml
L=$(line_of studies/impact/decreasing.csv '^200,')
ARGS=(studies/impact/bad_csv.toml)
FRAGS=("decreasing.csv:$L:" "increase" "200")
check route_decreasing_position

# --- draft gear ----------------------------------------------------------------------

new_case
ARGS=("$BASE" --set draft_gears.MT2.buff.mu_static=0.7)
FRAGS=("draft_gears.MT2.buff.mu_static = 0.7" "--set" "tan(wedge_angle_deg)")
check wedge_tan_not_above_mu

# --- TOML syntax and types -----------------------------------------------------------

new_case
sed 's/^\[solver\]/[solver/' "$BASE" > studies/impact/bad_syntax.toml
L=$(line_of studies/impact/bad_syntax.toml '^\[solver$')
ARGS=(studies/impact/bad_syntax.toml)
FRAGS=("studies/impact/bad_syntax.toml:$L:" "syntax")
check toml_syntax_table_header

new_case
sed 's/^max_time_s = .*/max_time_s = 1.0.0/' "$BASE" > studies/impact/bad_syntax.toml
L=$(line_of studies/impact/bad_syntax.toml '^max_time_s')
ARGS=(studies/impact/bad_syntax.toml)
FRAGS=("studies/impact/bad_syntax.toml:$L:" "syntax")
check toml_syntax_value

new_case
sed 's/^max_time_s = .*/max_time_s = "long"/' "$BASE" > studies/impact/bad_type.toml
L=$(line_of studies/impact/bad_type.toml '^max_time_s')
ARGS=(studies/impact/bad_type.toml)
FRAGS=("studies/impact/bad_type.toml:$L:" "solver.max_time_s" "must be a number")
check wrong_value_type

# --- output --------------------------------------------------------------------------

new_case
ARGS=("$BASE")
FRAGS=("nosuch_dir" "does not exist")
OUT=nosuch_dir/out.h5 PREEXIST=0 check output_dir_missing
if [ -e "$ROOT/nosuch_dir" ] || ls -d "$ROOT"/case.*/nosuch_dir > /dev/null 2>&1; then
  echo "FAIL output_dir_missing_not_created"
  echo "    the missing output directory was created"
  failures=$((failures + 1))
fi

# a run that starts writing and then fails (diverges): the partial file must go, and an
# existing OUT.h5 must survive. The limit is given in kN; the message must name the key
# the user can set.
new_case
ARGS=("$BASE" --set solver.max_abs_force_kN=100)
FRAGS=("diverged" "solver.max_abs_force_kN" "no output written")
check diverged_trip

# --- air brake ------------------------------------------------------------------------

new_case
ARGS=("$BASE" --set "air_brake.f1_propagation_speed_kPa_mps=[[50, 0.0], [170, 190]]")
FRAGS=("--set" "air_brake.f1_propagation_speed_kPa_mps" "must be > 0")
check air_brake_propagation_speed_not_positive

new_case
ARGS=("$BASE" --set "air_brake.f2_max_pressure_kPa_kPa=[[50, 300], [170, 200]]")
FRAGS=("air_brake.f2_max_pressure_kPa_kPa" "not monotone")
check air_brake_f2_not_monotone

new_case
ARGS=("$BASE" --set air_brake.sources=list --set "air_brake.source_vehicles=[0, 7]" --set "air_brake.source_delays_s=[0, 1]")
FRAGS=("air_brake.source_vehicles" "outside the consist" "0 to 1")
check air_brake_source_outside_consist

new_case
cat > studies/impact/over_reduction.csv <<'CSV'
time_s,traction,dynamic_brake,brake_reduction_kPa,emergency,independent_brake
0,0,0,0,0,0
1,0,0,650,0,0
CSV
ARGS=("$BASE" --set driving.mode=schedule --set driving.schedule_file=over_reduction.csv)
FRAGS=("over_reduction.csv:3" "650 kPa" "cannot exceed the brake-pipe pressure")
check air_brake_reduction_beyond_pipe

# --- environment ---------------------------------------------------------------------

new_case
export HAULSIM_KERNELS=avx512
ARGS=("$BASE")
FRAGS=("environment variable HAULSIM_KERNELS" "avx512" "allowed: auto, scalar")
check bad_kernels_variable
unset HAULSIM_KERNELS

echo
if [ "$failures" -ne 0 ]; then
  echo "$failures case(s) failed"
  exit 1
fi
echo "all cases passed"
