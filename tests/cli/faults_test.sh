#!/usr/bin/env bash
# Faults and bad input of the command line (issue 14): every case exits with its
# documented code (never a signal), says on stderr what is wrong (the file, key or
# value and what is allowed), and leaves nothing half-written: no OUT.h5, journal,
# lock or .partial file appears where a good output is expected, and whatever the
# user had (a pre-existing file, a sweep in progress) is unchanged.
#
# Usage: bash tests/cli/faults_test.sh BUILD/haulsim SOURCE_DIR
#
# One line per case, PASS, FAIL or SKIP (with the reason); the exit status is non-zero
# if any case failed. The full-disk and read-only cases mount small tmpfs file systems
# and are skipped, with a message, where that is not allowed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 HAULSIM SOURCE_DIR" >&2
  exit 2
fi
HAULSIM=$(realpath "$1")
SRC=$(realpath "$2")
PY=/usr/bin/python3
if [ ! -x "$HAULSIM" ]; then
  echo "$0: not an executable: $HAULSIM" >&2
  exit 2
fi

ROOT=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_faults.XXXXXX")
MOUNTS=()
cleanup() {
  local m
  for m in "${MOUNTS[@]}"; do umount "$m" 2> /dev/null; done
  rm -rf "$ROOT"
}
trap cleanup EXIT
failures=0
BASE=$SRC/studies/emergency_stop/dp.toml

# a small sweep: 2 s trips of the case-study train, 4 runs
study_head() {
  cat << EOF
scenario = "${1:-$BASE}"
set = ["solver.max_time_s=2", "solver.output_interval_s=1"]
seed = 3
design = "lhs"
samples = ${2:-4}
EOF
}
SLACK='
[[parameter]]
name = "slack"
path = "draft_gears.MT2.slack_mm"
distribution = "uniform"
min = 5.0
max = 25.0
'

new_case() {
  CASE_DIR=$(mktemp -d "$ROOT/case.XXXXXX")
  cd "$CASE_DIR" || exit 2
}

# expect NAME RC CMD...: runs CMD (stdout and stderr into files) and checks the exit
# status against RC and stderr against FRAGS (fixed strings it must contain); then the
# extra checks given in the array CHECKS (shell conditions that must hold, each with
# its description after a '|').
expect() {
  local name=$1 want=$2
  shift 2
  local reasons=() rc f c cond what
  timeout 300 "$@" > stdout.txt 2> stderr.txt
  rc=$?
  if [ "$rc" -ne "$want" ]; then
    reasons+=("exit status $rc, expected $want")
  fi
  if grep -q -E 'terminate called|Assertion|Segmentation|Aborted|core dumped' stderr.txt; then
    reasons+=("stderr shows a crash, not a clean error")
  fi
  for f in "${FRAGS[@]}"; do
    if ! grep -q -F -- "$f" stderr.txt; then
      reasons+=("stderr lacks: $f")
    fi
  done
  for c in "${CHECKS[@]}"; do
    cond=${c%%|*}
    what=${c#*|}
    if ! eval "$cond"; then
      reasons+=("$what")
    fi
  done
  report "$name" "$rc" "$*"
  FRAGS=()
  CHECKS=()
}

# report NAME RC CMD: PASS or FAIL from `reasons` (of the caller)
report() {
  if [ ${#reasons[@]} -eq 0 ]; then
    echo "PASS $1"
  else
    echo "FAIL $1"
    for f in "${reasons[@]}"; do echo "    $f"; done
    echo "    command: $3   (exit $2)"
    sed 's/^/    stderr: /' stderr.txt | head -20
    failures=$((failures + 1))
  fi
  cd "$ROOT" || exit 2
}

skip() {
  echo "SKIP $1: $2"
  cd "$ROOT" || exit 2
}

FRAGS=()
CHECKS=()
NO_SWEEP_FILES='[ ! -e out.h5 ] && [ ! -e out.h5.journal ] && [ ! -e out.h5.lock ] && [ ! -e out.h5.partial ]|a sweep file, journal, lock or partial file was left behind'

# --- the command line -------------------------------------------------------------------

new_case
FRAGS=("Subcommands:" "run" "sweep" "give a subcommand")
expect bare_haulsim_prints_usage 106 "$HAULSIM"

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("--threads 100000" "1 to 1024" "0 for all cores")
CHECKS=("$NO_SWEEP_FILES")
expect threads_too_many 2 "$HAULSIM" sweep study.toml -o out.h5 -q --threads 100000

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("--threads -1" "1 to 1024")
CHECKS=("$NO_SWEEP_FILES")
expect threads_negative 2 "$HAULSIM" sweep study.toml -o out.h5 -q --threads -1

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
"$HAULSIM" sweep study.toml -o out.h5 -q > /dev/null 2>&1
cp out.h5 before.h5
FRAGS=("--resume and --overwrite exclude each other")
CHECKS=('cmp -s out.h5 before.h5|out.h5 was changed' '[ ! -e out.h5.journal ] && [ ! -e out.h5.lock ]|a journal or lock was left')
expect resume_with_overwrite 2 "$HAULSIM" sweep study.toml -o out.h5 -q --resume --overwrite

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("--shard 1/99999999999" "k/N with 1 <= k <= N")
CHECKS=("$NO_SWEEP_FILES")
expect shard_count_overflows_int 2 "$HAULSIM" sweep study.toml -o out.h5 -q --shard 1/99999999999

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("--shard 1/9" "the study has 4 runs" "at most 4")
CHECKS=("$NO_SWEEP_FILES")
expect shard_count_above_the_runs 2 "$HAULSIM" sweep study.toml -o out.h5 -q --shard 1/9

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("nosuch_dir" "does not exist")
CHECKS=('[ ! -e nosuch_dir ]|the missing directory was created')
expect sweep_output_dir_missing 4 "$HAULSIM" sweep study.toml -o nosuch_dir/out.h5 -q

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
mkdir out_dir
FRAGS=("out_dir is a directory")
CHECKS=('[ -d out_dir ] && [ -z "$(ls -A out_dir)" ]|the directory was changed')
expect sweep_output_is_a_directory 2 "$HAULSIM" sweep study.toml -o out_dir -q

new_case
FRAGS=("$BASE is a scenario file, not a study" "haulsim run")
CHECKS=("$NO_SWEEP_FILES")
expect sweep_on_a_scenario 2 "$HAULSIM" sweep "$BASE" -o out.h5 -q

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("study.toml is a study file, not a scenario" "haulsim sweep study.toml")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left behind')
expect run_on_a_study 2 "$HAULSIM" run study.toml -o out.h5 -q

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
"$HAULSIM" sweep study.toml -o sweep.h5 -q > /dev/null 2>&1
FRAGS=("--from-sweep sweep.h5 needs --run K")
CHECKS=('[ ! -e trip.h5 ] && [ ! -e trip.h5.partial ]|a trip file was left behind')
expect run_from_sweep_without_run 2 "$HAULSIM" run --from-sweep sweep.h5 -o trip.h5 -q

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
"$HAULSIM" sweep study.toml -o sweep.h5 -q > /dev/null 2>&1
FRAGS=("--set solver.force_tolerance_kN=4: not allowed with --from-sweep sweep.h5" "replays the sweep's values exactly")
CHECKS=('[ ! -e trip.h5 ] && [ ! -e trip.h5.partial ]|a trip file was left behind')
expect run_from_sweep_with_set 2 "$HAULSIM" run --from-sweep sweep.h5 --run 0 --set solver.force_tolerance_kN=4 \
  -o trip.h5 -q

new_case
"$HAULSIM" run "$BASE" --set solver.max_time_s=2 -o trip.h5 -q > /dev/null 2>&1
cp trip.h5 before.h5
FRAGS=("trip.h5: this is not a sweep file" "trip file" "haulsim sweep")
CHECKS=('cmp -s trip.h5 before.h5|the trip file was changed')
expect stats_on_a_trip_file 2 "$HAULSIM" stats trip.h5

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("study.toml: this is not a sweep file" "not an HDF5 file" "it is a study file")
expect stats_on_a_toml_file 2 "$HAULSIM" stats study.toml

new_case
FRAGS=("nosuch.h5" "file not found")
expect stats_on_a_missing_file 2 "$HAULSIM" stats nosuch.h5

# --- study checks -------------------------------------------------------------------

new_case
{
  study_head | sed 's/^design = .*/design = "grid"/'
  echo 'grid_levels = 1000'
  for i in $(seq 1 22); do
    printf '\n[[parameter]]\nname = "slack%d"\npath = "draft_gears.MT2.slack_mm"\ndistribution = "uniform"\nmin = 5.0\nmax = 25.0\n' "$i"
  done
} > study.toml
FRAGS=("study.toml" "design \"grid\" has 1000 x 1000" "more than 1.8e19" "at most 10000000")
CHECKS=("$NO_SWEEP_FILES")
expect grid_run_count_overflows 2 "$HAULSIM" sweep study.toml -o out.h5 -q

new_case
{
  study_head | sed 's/^design = .*/design = "grid"/'
  echo 'grid_levels = 1000'
  for i in 1 2 3; do
    printf '\n[[parameter]]\nname = "slack%d"\npath = "draft_gears.MT2.slack_mm"\ndistribution = "uniform"\nmin = 5.0\nmax = 25.0\n' "$i"
  done
} > study.toml
FRAGS=("design \"grid\" has 1000 x 1000 x 1000" "= 1000000000 runs" "at most 10000000")
CHECKS=("$NO_SWEEP_FILES")
expect grid_run_count_above_the_maximum 2 "$HAULSIM" sweep study.toml -o out.h5 -q

new_case
{
  study_head | sed -e 's/^design = .*/design = "saltelli"/' -e 's/^samples = .*/samples = 8388608/'
  echo "$SLACK"
  printf '\n[[parameter]]\nname = "delay"\npath = "air_brake.dp_delay_s"\ndistribution = "uniform"\nmin = 0.0\nmax = 3.0\n'
} > study.toml
FRAGS=("design \"saltelli\" has 8388608 x 4" "33554432 runs" "at most 10000000")
CHECKS=("$NO_SWEEP_FILES")
expect saltelli_run_count_above_the_maximum 2 "$HAULSIM" sweep study.toml -o out.h5 -q

new_case
{
  study_head
  echo "$SLACK"
  printf '\n[[parameter]]\nname = "slack"\npath = "air_brake.dp_delay_s"\ndistribution = "uniform"\nmin = 0.0\nmax = 3.0\n'
} > study.toml
L=$(grep -n '^\[\[parameter\]\]' study.toml | sed -n 2p | cut -d: -f1)
FRAGS=("study.toml:$L: parameter[2] name = \"slack\" is already the name of parameter[1]" "must be unique")
CHECKS=("$NO_SWEEP_FILES")
expect duplicate_parameter_names 2 "$HAULSIM" sweep study.toml -o out.h5 -q

# --- scenario and CSV files -------------------------------------------------------------

# a copy of the emergency-stop case (scenario, route, schedule) and the vehicle library
copy_case() {
  mkdir -p studies data
  cp -r "$SRC/studies/emergency_stop" studies/
  cp -r "$SRC/data/vehicles" data/
  SC=studies/emergency_stop/dp.toml
}

new_case
copy_case
printf '\xef\xbb\xbf' > studies/emergency_stop/bom.csv
cat studies/emergency_stop/tangent.csv >> studies/emergency_stop/bom.csv
sed -i 's/^file = "tangent.csv"/file = "bom.csv"/' $SC
CHECKS=('[ -f out.h5 ] && [ ! -e out.h5.partial ]|no trip file was written')
expect route_csv_with_a_bom_is_read 0 "$HAULSIM" run $SC --set solver.max_time_s=2 -o out.h5 -q

new_case
copy_case
printf '\xef\xbb\xbf' > studies/emergency_stop/bom.schedule.csv
cat studies/emergency_stop/emergency.schedule.csv >> studies/emergency_stop/bom.schedule.csv
sed -i 's/^schedule_file = .*/schedule_file = "bom.schedule.csv"/' $SC
CHECKS=('[ -f out.h5 ] && [ ! -e out.h5.partial ]|no trip file was written')
expect schedule_csv_with_a_bom_is_read 0 "$HAULSIM" run $SC --set solver.max_time_s=2 -o out.h5 -q

# the BOM is not part of the first column's name: the file gives the same trip
new_case
copy_case
printf '\xef\xbb\xbf' > studies/emergency_stop/bom.csv
cat studies/emergency_stop/tangent.csv >> studies/emergency_stop/bom.csv
cp $SC plain.toml.in
"$HAULSIM" run $SC --set solver.max_time_s=2 -o plain.h5 -q > /dev/null 2>&1
sed -i 's/^file = "tangent.csv"/file = "bom.csv"/' $SC
CHECKS=("$PY -c 'import h5py,numpy,sys; a=h5py.File(\"plain.h5\");b=h5py.File(\"out.h5\"); sys.exit(0 if numpy.array_equal(a[\"/history/velocity\"][()], b[\"/history/velocity\"][()]) else 1)'|the trip over the BOM file differs from the one over the plain file")
expect route_csv_with_a_bom_gives_the_same_trip 0 "$HAULSIM" run $SC --set solver.max_time_s=2 -o out.h5 -q

new_case
copy_case
printf 'position_m,elevation_m,curve_radius_m,speed_limit_kmh,elevation_m\n0,0,0,100,0\n6000,0,0,100,0\n' > studies/emergency_stop/dup.csv
sed -i 's/^file = "tangent.csv"/file = "dup.csv"/' $SC
echo "dummy" > out.h5
FRAGS=("dup.csv:1:" "column 'elevation_m' appears twice" "columns 2 and 5")
CHECKS=('[ "$(cat out.h5)" = dummy ] && [ ! -e out.h5.partial ]|out.h5 was changed or a partial file left')
expect csv_duplicate_column 2 "$HAULSIM" run $SC -o out.h5 -q

new_case
copy_case
printf 'position_m,elevation_m,curve_radius_m,speed_limit_kmh\n0,0,0,100\n6000,0\0001,0,100\n' > studies/emergency_stop/nul.csv
sed -i 's/^file = "tangent.csv"/file = "nul.csv"/' $SC
FRAGS=("nul.csv:3:" "NUL byte" "character 7")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left')
expect csv_nul_byte 2 "$HAULSIM" run $SC -o out.h5 -q

new_case
copy_case
printf 'position_m,elevation_m,curve_radius_m,speed_limit_kmh\n0,0,0,100\n3000,0,0,100\n3001,1000,0,100\n6000,1000,0,100\n' > studies/emergency_stop/step.csv
sed -i 's/^file = "tangent.csv"/file = "step.csv"/' $SC
FRAGS=("step.csv:4:" "elevation_m 1000 after 0 m on line 3" "grade of 1e+06 per mille" "allowed: [-100, 100]")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left')
expect route_elevation_step_grade 2 "$HAULSIM" run $SC -o out.h5 -q

new_case
copy_case
mkdir studies/emergency_stop/route_dir
sed -i 's/^file = "tangent.csv"/file = "route_dir"/' $SC
L=$(grep -n '^file = ' $SC | cut -d: -f1)
FRAGS=("dp.toml:$L:" "route.file" "route_dir is a directory" "must name a route CSV file")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left')
expect route_file_is_a_directory 2 "$HAULSIM" run $SC -o out.h5 -q

new_case
copy_case
mkdir studies/emergency_stop/sched_dir
sed -i 's/^schedule_file = .*/schedule_file = "sched_dir"/' $SC
FRAGS=("driving.schedule_file" "sched_dir is a directory")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left')
expect schedule_file_is_a_directory 2 "$HAULSIM" run $SC -o out.h5 -q

new_case
mkdir scen_dir
FRAGS=("scen_dir: is a directory, not a file")
CHECKS=('[ ! -e out.h5 ] && [ ! -e out.h5.partial ]|a trip file was left')
expect scenario_is_a_directory 2 "$HAULSIM" run scen_dir -o out.h5 -q

new_case
mkdir out_dir
FRAGS=("out_dir is a directory")
CHECKS=('[ -d out_dir ] && [ -z "$(ls -A out_dir)" ]|the directory was changed')
expect run_output_is_a_directory 2 "$HAULSIM" run "$BASE" -o out_dir -q

# --- the TOML emitter ------------------------------------------------------------------

# a title with control characters: --print-config must print valid TOML that reads back
# to the same title, and a sweep over that base scenario runs (every run done, exit 0)
new_case
copy_case
sed -i 's/^title = .*/title = "a\\u0001b\\rc\\td \\"q\\" \\\\ e"/' $SC
cat > check_title.py << 'EOF'
import sys, tomllib
text = open(sys.argv[1]).read()
t = tomllib.loads(text)
want = 'a\x01b\rc\td "q" \\ e'
sys.exit(0 if t["title"] == want else 1)
EOF
"$HAULSIM" run $SC --print-config > resolved.toml 2> stderr.txt
rc=$?
reasons=()
[ "$rc" -eq 0 ] || reasons+=("--print-config exit status $rc")
$PY check_title.py resolved.toml || reasons+=("--print-config printed TOML that does not read back to the title")
cp resolved.toml studies/emergency_stop/resolved.toml
{
  study_head "$CASE_DIR/studies/emergency_stop/resolved.toml"
  echo "$SLACK"
} > study.toml
"$HAULSIM" sweep study.toml -o out.h5 -q > stdout.txt 2> stderr.txt
rc=$?
[ "$rc" -eq 0 ] || reasons+=("a sweep over the printed scenario exits $rc, expected 0")
{
  study_head "$CASE_DIR/$SC"
  echo "$SLACK"
} > study2.toml
"$HAULSIM" sweep study2.toml -o out2.h5 -q > stdout.txt 2> stderr.txt
rc=$?
[ "$rc" -eq 0 ] || reasons+=("a sweep over the scenario with that title exits $rc, expected 0")
report print_config_escapes_control_characters "$rc" "haulsim run --print-config; haulsim sweep"

# a sweep in which every run fails exits 3 and says so
new_case
{
  study_head | sed 's/^set = .*/set = ["solver.max_time_s=2", "solver.output_interval_s=1", "solver.max_abs_force_kN=100"]/'
  echo "$SLACK"
} > study.toml
FRAGS=("4 of 4 runs failed" "diverged" "every run failed (exit 3)")
CHECKS=('[ -f out.h5 ] && [ ! -e out.h5.journal ] && [ ! -e out.h5.lock ]|the complete file is missing, or a journal or lock was left')
expect sweep_every_run_failed 3 "$HAULSIM" sweep study.toml -o out.h5 -q

# --- limits of the file system: ulimit -f -------------------------------------------------

# `ulimit -f` (SIGXFSZ is ignored, so the write fails cleanly): no partial file, and an
# existing trip file survives
new_case
printf 'existing trip file\n' > out.h5
cp out.h5 before.h5
FRAGS=("error:" "File too large" "no output written to out.h5" "the existing file is unchanged")
CHECKS=('[ ! -e out.h5.partial ]|out.h5.partial was left behind' 'cmp -s out.h5 before.h5|the existing out.h5 was changed')
expect run_file_size_limit 4 bash -c "ulimit -f 64; exec \"$HAULSIM\" run \"$BASE\" --set solver.max_time_s=60 -o out.h5 -q"

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
FRAGS=("error:" "File too large")
CHECKS=('[ ! -e out.h5.partial ] && [ ! -e out.h5.lock ]|a partial or lock file was left')
expect sweep_file_size_limit 4 bash -c "ulimit -f 4; exec \"$HAULSIM\" sweep study.toml -o out.h5 -q"

# --- signals during `run` ---------------------------------------------------------------

# SIGTERM or SIGINT while the trip runs: exit 128 + signal, a message, no partial file,
# and the existing trip file unchanged. The trip is the first 3000 s of the case-study
# route, seconds of work (the DP stop of $BASE ends after 55 s simulated, which a fast
# build finishes within the half second the test waits before the signal).
for sig in TERM INT; do
  new_case
  printf 'existing trip file\n' > out.h5
  cp out.h5 before.h5
  "$HAULSIM" run "$SRC/studies/tdeas_case/trip.toml" --set solver.max_time_s=3000 -o out.h5 > stdout.txt 2> stderr.txt &
  pid=$!
  end=$((SECONDS + 60))
  while [ ! -e out.h5.partial ] && [ "$SECONDS" -lt "$end" ]; do sleep 0.05; done
  sleep 0.5
  kill -$sig $pid
  wait $pid
  rc=$?
  reasons=()
  want=$([ $sig = TERM ] && echo 143 || echo 130)
  [ "$rc" -eq "$want" ] || reasons+=("exit status $rc, expected $want")
  grep -q -F "interrupted by SIG$sig" stderr.txt || reasons+=("stderr lacks: interrupted by SIG$sig")
  grep -q -F "no output written to out.h5" stderr.txt || reasons+=("stderr lacks: no output written to out.h5")
  [ ! -e out.h5.partial ] || reasons+=("out.h5.partial was left behind")
  cmp -s out.h5 before.h5 || reasons+=("the existing out.h5 was changed")
  report run_interrupted_by_sig$sig "$rc" "haulsim run (SIG$sig)"
done

# --- full and read-only file systems (small tmpfs mounts) --------------------------------

# mount_tmpfs DIR SIZE: true if a tmpfs of SIZE is mounted on DIR
mount_tmpfs() {
  mkdir -p "$1"
  if mount -t tmpfs -o "size=$2" tmpfs "$1" 2> /dev/null; then
    MOUNTS+=("$1")
    return 0
  fi
  return 1
}

new_case
if mount_tmpfs "$CASE_DIR/mnt" 64k; then
  study_head > study.toml
  echo "$SLACK" >> study.toml
  FRAGS=("error:" "mnt/q.h5" "No space left on device")
  CHECKS=('[ ! -e mnt/q.h5.partial ] && [ ! -e mnt/q.h5.lock ]|a partial or lock file was left')
  expect sweep_full_disk 4 "$HAULSIM" sweep study.toml -o mnt/q.h5 -q
else
  skip sweep_full_disk "cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN)"
fi

new_case
if mount_tmpfs "$CASE_DIR/mnt" 256k; then
  FRAGS=("error:" "No space left on device" "no output written to mnt/trip.h5")
  CHECKS=('[ ! -e mnt/trip.h5.partial ] && [ ! -e mnt/trip.h5 ]|a partial or trip file was left')
  expect run_full_disk 4 "$HAULSIM" run "$BASE" --set solver.max_time_s=60 -o mnt/trip.h5 -q
else
  skip run_full_disk "cannot mount a tmpfs here"
fi

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
"$HAULSIM" sweep study.toml -o made.h5 -q > /dev/null 2>&1
size=$(( ($(stat -c %s made.h5) + 8191) / 4096 * 4096 ))
if mount_tmpfs "$CASE_DIR/mnt" "$((size + 4096))"; then
  cp made.h5 mnt/s.h5
  dd if=/dev/zero of=mnt/filler bs=4096 > /dev/null 2>&1
  FRAGS=("error:" "mnt/s.h5")
  CHECKS=('[ -e mnt/s.h5 ]|the sweep file was removed')
  # where stats is read-only unless --write, it is the writing stats that meets the full disk
  WRITE=()
  "$HAULSIM" stats --help 2>&1 | grep -q -- '--write' && WRITE=(--write)
  expect stats_full_disk 4 "$HAULSIM" stats mnt/s.h5 ${WRITE[@]+"${WRITE[@]}"}
else
  skip stats_full_disk "cannot mount a tmpfs here"
fi

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
if mount_tmpfs "$CASE_DIR/mnt" 1m; then
  echo "a file of the user" > mnt/mine.txt
  mount -o remount,ro "$CASE_DIR/mnt"
  FRAGS=("error:" "mnt/x.h5.lock" "Read-only file system")
  CHECKS=('[ "$(ls mnt)" = mine.txt ]|the read-only directory changed')
  expect sweep_read_only_file_system 4 "$HAULSIM" sweep study.toml -o mnt/x.h5 -q
else
  skip sweep_read_only_file_system "cannot mount a tmpfs here"
fi

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
if mount_tmpfs "$CASE_DIR/mnt" 4m; then
  "$HAULSIM" sweep study.toml -o mnt/x.h5 -q > /dev/null 2>&1
  cp mnt/x.h5 before.h5
  mount -o remount,ro "$CASE_DIR/mnt"
  FRAGS=("error:" "Read-only file system")
  CHECKS=('cmp -s mnt/x.h5 before.h5|the sweep file changed')
  expect sweep_resume_on_read_only_file_system 4 "$HAULSIM" sweep study.toml -o mnt/x.h5 -q --resume
else
  skip sweep_resume_on_read_only_file_system "cannot mount a tmpfs here"
fi

new_case
if mount_tmpfs "$CASE_DIR/mnt" 1m; then
  mount -o remount,ro "$CASE_DIR/mnt"
  FRAGS=("error:" "mnt/trip.h5" "Read-only file system")
  CHECKS=('[ -z "$(ls -A mnt)" ]|the read-only directory changed')
  expect run_read_only_file_system 4 "$HAULSIM" run "$BASE" --set solver.max_time_s=2 -o mnt/trip.h5 -q
else
  skip run_read_only_file_system "cannot mount a tmpfs here"
fi

new_case
study_head > study.toml
echo "$SLACK" >> study.toml
"$HAULSIM" sweep study.toml -o p1.h5 -q --shard 1/2 > /dev/null 2>&1
"$HAULSIM" sweep study.toml -o p2.h5 -q --shard 2/2 > /dev/null 2>&1
if mount_tmpfs "$CASE_DIR/mnt" 1m; then
  mount -o remount,ro "$CASE_DIR/mnt"
  FRAGS=("error: merge:" "mnt/m.h5" "Read-only file system")
  CHECKS=('[ -z "$(ls -A mnt)" ]|the read-only directory changed' '[ -f p1.h5 ] && [ -f p2.h5 ]|a part was removed')
  expect merge_read_only_file_system 4 "$HAULSIM" merge mnt/m.h5 p1.h5 p2.h5 -q
else
  skip merge_read_only_file_system "cannot mount a tmpfs here"
fi

new_case
"$HAULSIM" run "$BASE" --set solver.max_time_s=2 -o trip.h5 -q > /dev/null 2>&1
FRAGS=("error: merge: trip.h5: this is not a sweep file" "trip file")
CHECKS=('[ ! -e m.h5 ] && [ ! -e m.h5.merging ]|a merged file was left')
expect merge_of_a_trip_file 2 "$HAULSIM" merge m.h5 trip.h5 -q

echo
if [ "$failures" -ne 0 ]; then
  echo "$failures case(s) failed"
  exit 1
fi
echo "all cases passed"
