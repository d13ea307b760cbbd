#!/usr/bin/env bash
# Faults of a running sweep (issue 14): signals, a damaged or torn journal,
# hand-crafted journal records, a second writer, and a journal that cannot be written
# (a full disk). In every case the exit code and the message are checked, and then
# the sweep is resumed to the end and compared with an uninterrupted sweep of the same
# study: the design, statuses, messages and results must be bit-identical, so no run
# was lost, no garbage was folded in, and no finished run was counted without its
# journal record.
#
# Usage: bash tests/cli/sweep_faults_test.sh BUILD/haulsim SOURCE_DIR
#
# One line per case, PASS, FAIL or SKIP (with the reason); the exit status is non-zero
# if any case failed. The full-disk case mounts a small tmpfs and is skipped where
# that is not allowed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 HAULSIM SOURCE_DIR" >&2
  exit 2
fi
HAULSIM=$(realpath "$1")
SRC=$(realpath "$2")
PY=/usr/bin/python3
BASE=$SRC/studies/emergency_stop/dp.toml

ROOT=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_sweep_faults.XXXXXX")
MOUNTS=()
BG=()
cleanup() {
  local p m
  for p in "${BG[@]}"; do kill -9 "$p" 2> /dev/null; done
  for m in "${MOUNTS[@]}"; do umount "$m" 2> /dev/null; done
  rm -rf "$ROOT"
}
trap cleanup EXIT
failures=0

# tools: compare two sweep files; check, count and extend a journal
cat > "$ROOT/tools.py" << 'EOF'
import sys

def fnv(s):
    h = 1469598103934665603
    for c in s.encode():
        h = ((h ^ c) * 1099511628211) % (1 << 64)
    return h

def lines(path):
    text = open(path, "rb").read().decode("latin-1")
    parts = text.split("\n")
    return parts[:-1], parts[-1]  # complete lines, the rest (a torn line or "")

def valid(line):
    sp = line.rfind(" ")
    return line.startswith("R ") and sp > 0 and str(fnv(line[:sp])) == line[sp + 1:]

cmd = sys.argv[1]
if cmd == "compare":
    import h5py, numpy as np
    a, b = h5py.File(sys.argv[2], "r"), h5py.File(sys.argv[3], "r")
    bad = []
    names = ["/design/values", "/runs/status", "/runs/message"] + ["/results/" + k for k in a["/results"]]
    for n in names:
        if n not in b:
            bad.append(n + " missing")
            continue
        x, y = a[n][()], b[n][()]
        if x.dtype.kind == "f":
            same = x.shape == y.shape and np.array_equal(x.view(np.uint64), y.view(np.uint64)) or \
                   (x.shape == y.shape and np.array_equal(np.isnan(x), np.isnan(y)) and
                    np.array_equal(x[~np.isnan(x)].view(np.uint64), y[~np.isnan(y)].view(np.uint64)))
        else:
            same = x.shape == y.shape and (x == y).all()
        if not same:
            bad.append(n + " differs")
    if set(a["/results"]) != set(b["/results"]):
        bad.append("the /results datasets differ")
    want_hist = int(sys.argv[4]) if len(sys.argv) > 4 else None
    if want_hist is not None:
        got = len(b["/histories"]) if "/histories" in b else 0
        if got != want_hist:
            bad.append("%d kept histories, expected %d" % (got, want_hist))
    print("; ".join(bad))
    sys.exit(1 if bad else 0)
elif cmd == "records":  # valid records, with repeats
    full, rest = lines(sys.argv[2])
    print(sum(1 for l in full[1:] if valid(l)))
elif cmd == "check":  # every complete line after the header is a valid record
    full, rest = lines(sys.argv[2])
    bad = [l for l in full[1:] if not valid(l)]
    print("%d invalid line(s)%s" % (len(bad), (": " + bad[0][:80]) if bad else ""))
    sys.exit(1 if bad or rest else 0)
elif cmd == "craft":  # appends records that pass the checksum but not the field checks
    path, runs, nout = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    outs = " ".join(["0x1p+0"] * nout)
    bodies = [
        "R 0 1 1 0x1p+0 -",                          # too few outputs
        "R 1 1 %d %s zz" % (nout, outs),             # a message that is not hex
        "R 2 1 99999999999 %s -" % outs,             # a huge output count
        "R 3 7 %d %s -" % (nout, outs),              # status 7
        "R %d 1 %d %s -" % (runs + 5, nout, outs),   # a run outside the design
        "R 0 1 %d %s - extra" % (nout, outs),        # a field too many
    ]
    with open(path, "a") as f:
        for b in bodies:
            f.write("%s %d\n" % (b, fnv(b)))
    print(len(bodies))
EOF
T="$PY $ROOT/tools.py"

# 12 runs of a 20 s trip, one thread: each run takes a fraction of a second
write_study() {
  cat > "$1" << EOF
scenario = "$BASE"
set = ["solver.max_time_s=20", "solver.output_interval_s=5"]
seed = 11
design = "lhs"
samples = ${2:-12}

[[parameter]]
name = "slack"
path = "draft_gears.MT2.slack_mm"
distribution = "uniform"
min = 5.0
max = 25.0

[[parameter]]
name = "dp_delay"
path = "air_brake.dp_delay_s"
distribution = "uniform"
min = 0.0
max = 3.0
${3:-}
EOF
}

# the uninterrupted sweeps to compare with
cd "$ROOT" || exit 2
write_study ref_study.toml
"$HAULSIM" sweep ref_study.toml -o ref.h5 -q --threads 1 > /dev/null 2> ref.err || { cat ref.err; exit 1; }
# eight kept histories: the Ctrl-C case below signals at the first one replayed, and
# seven more replays keep it well inside the replay however fast the build is
HIST='
[histories]
first = 8
interval_s = 5.0'
write_study ref_hist_study.toml 12 "$HIST"
"$HAULSIM" sweep ref_hist_study.toml -o ref_hist.h5 -q --threads 1 > /dev/null 2> ref.err || { cat ref.err; exit 1; }

new_case() {
  CASE_DIR=$(mktemp -d "$ROOT/case.XXXXXX")
  cd "$CASE_DIR" || exit 2
  reasons=()
}

# start_sweep TAG ARGS...: a sweep in the background (pid in SWEEP_PID)
start_sweep() {
  local tag=$1
  shift
  "$HAULSIM" sweep "$@" > "$tag.out" 2> "$tag.err" &
  SWEEP_PID=$!
  BG+=("$SWEEP_PID")
}

# wait_for TIMEOUT CONDITION: polls the shell condition every 20 ms
wait_for() {
  local end=$((SECONDS + $1))
  while ! eval "$2"; do
    if [ "$SECONDS" -ge "$end" ]; then return 1; fi
    sleep 0.02
  done
}

records() { [ -f "$1" ] && $T records "$1" || echo 0; }

# finish_sweep PID: its exit status in RC
finish_sweep() {
  wait "$1"
  RC=$?
}

# resume_to_end STUDY [REF [HISTORIES]]: resumes the sweep in out.h5 to the end and
# compares it with REF; ALREADY gets the "already done" count it reported
resume_to_end() {
  "$HAULSIM" sweep "$1" -o out.h5 --resume --threads 1 > resume.out 2> resume.err
  local rc=$?
  [ "$rc" -eq 0 ] || reasons+=("the final --resume exits $rc: $(tail -2 resume.err)")
  ALREADY=$(sed -n 's/.* \([0-9]*\) already done.*/\1/p' resume.err | head -1)
  local cmp
  cmp=$($T compare "${2:-$ROOT/ref.h5}" out.h5 ${3:-}) || reasons+=("after --resume the file differs from an uninterrupted sweep: $cmp")
  [ ! -e out.h5.journal ] && [ ! -e out.h5.lock ] || reasons+=("a journal or lock file is left after the sweep finished")
}

crash_free() {
  if grep -q -E 'terminate called|Assertion|Segmentation|Aborted|core dumped' "$@" 2> /dev/null; then
    reasons+=("stderr shows a crash")
  fi
}

has() {  # has FILE TEXT...
  local f=$1 x
  shift
  for x in "$@"; do grep -q -F -- "$x" "$f" || reasons+=("$f lacks: $x"); done
}

report() {
  if [ ${#reasons[@]} -eq 0 ]; then
    echo "PASS $1"
  else
    echo "FAIL $1"
    local r
    for r in "${reasons[@]}"; do echo "    $r"; done
    for r in *.err; do sed "s|^|    $r: |" "$r" | tail -8; done
    failures=$((failures + 1))
  fi
  cd "$ROOT" || exit 2
}

# interrupt_after N SIGNAL: a sweep of study.toml into out.h5, stopped by SIGNAL once
# the journal holds N records
interrupt_after() {
  start_sweep first study.toml -o out.h5 --threads 1
  wait_for 120 "[ \$(records out.h5.journal) -ge $1 ]" || reasons+=("the journal never reached $1 records")
  kill "-$2" "$SWEEP_PID"
  finish_sweep "$SWEEP_PID"
}

# --- signals ---------------------------------------------------------------------------

new_case
write_study study.toml
interrupt_after 2 TERM
[ "$RC" -eq 143 ] || reasons+=("SIGTERM: exit status $RC, expected 143")
has first.err "interrupted by SIGTERM" "continue with --resume"
crash_free first.err
[ ! -e out.h5.lock ] || reasons+=("the lock file is left after SIGTERM")
n=$(records out.h5.journal)
resume_to_end study.toml
[ "$ALREADY" = "$n" ] || reasons+=("--resume found $ALREADY runs done, the journal had $n records")
report sigterm_then_resume

new_case
write_study study.toml
interrupt_after 2 INT
[ "$RC" -eq 130 ] || reasons+=("SIGINT: exit status $RC, expected 130")
has first.err "interrupted by SIGINT" "continue with --resume"
resume_to_end study.toml
report sigint_then_resume

# Ctrl-C while the kept histories are replayed: a message, exit 130, and a --resume
# that writes them
new_case
write_study study.toml 12 "$HIST"
start_sweep first study.toml -o out.h5 --threads 1
wait_for 120 "grep -q 'kept the history of run' first.err" || reasons+=("no history was replayed")
kill -INT "$SWEEP_PID"
finish_sweep "$SWEEP_PID"
[ "$RC" -eq 130 ] || reasons+=("SIGINT during the histories: exit status $RC, expected 130")
has first.err "interrupted by SIGINT (Ctrl-C) while the kept histories were replayed" "continue with --resume"
crash_free first.err
[ -e out.h5.journal ] || reasons+=("the journal was removed before the histories were written")
resume_to_end study.toml "$ROOT/ref_hist.h5" 8
report sigint_during_history_replay

# --- the journal ---------------------------------------------------------------------

# a torn last record: the next record starts on a fresh line and nothing is swallowed
new_case
write_study study.toml
interrupt_after 3 TERM
n=$(records out.h5.journal)
truncate -s -7 out.h5.journal
start_sweep second study.toml -o out.h5 --resume --threads 1
wait_for 120 "[ \$(records out.h5.journal) -ge $((n + 1)) ]" || reasons+=("the resumed sweep journaled no new record")
kill -TERM "$SWEEP_PID"
finish_sweep "$SWEEP_PID"
[ "$RC" -eq 143 ] || reasons+=("the resumed sweep: exit status $RC, expected 143")
has second.err "ends in a torn record"
chk=$($T check out.h5.journal) || reasons+=("journal after the torn record: $chk")
m=$(records out.h5.journal)
resume_to_end study.toml
[ "$ALREADY" = "$m" ] || reasons+=("--resume found $ALREADY runs done, the journal had $m valid records")
report journal_torn_record

# records with a good checksum but bad fields are ignored and counted, never folded in
new_case
write_study study.toml
interrupt_after 2 TERM
nout=$($PY -c "import h5py; print(len(h5py.File('out.h5','r')['/results']))")
n=$(records out.h5.journal)
k=$($T craft out.h5.journal 12 "$nout")
cp out.h5.journal journal.before
resume_to_end study.toml
has resume.err "ignored $k damaged or invalid record(s)" "kept as out.h5.journal.damaged"
crash_free resume.err
cmp -s journal.before out.h5.journal.damaged || reasons+=("the damaged journal was not kept as it was")
[ "$ALREADY" = "$n" ] || reasons+=("--resume found $ALREADY runs done, expected the $n valid records")
report journal_crafted_records

# an empty journal (a kill before its header was written)
new_case
write_study study.toml
interrupt_after 2 TERM
: > out.h5.journal
resume_to_end study.toml
has resume.err "holds no records"
crash_free resume.err
report journal_empty

# a damaged header beside the study's own file: the records are recovered
new_case
write_study study.toml
interrupt_after 2 TERM
n=$(records out.h5.journal)
sed -i '1s/^haulsim-journal/haulsim-journ@l/' out.h5.journal
cp out.h5.journal journal.before
resume_to_end study.toml
has resume.err "the header of out.h5.journal is damaged" "has this study's hash" "kept as out.h5.journal.damaged"
[ "$ALREADY" = "$n" ] || reasons+=("--resume found $ALREADY runs done, expected the $n recovered records")
cmp -s journal.before out.h5.journal.damaged || reasons+=("the damaged journal was not kept as it was")
report journal_damaged_header_recovered

# a damaged header and no file to confirm the study: refused, nothing changed
new_case
write_study study.toml
interrupt_after 2 TERM
rm out.h5
sed -i '1s/^haulsim-journal/haulsim-journ@l/' out.h5.journal
cp out.h5.journal journal.before
"$HAULSIM" sweep study.toml -o out.h5 --resume -q > resume.out 2> resume.err
rc=$?
[ "$rc" -eq 2 ] || reasons+=("exit status $rc, expected 2")
has resume.err "the header of out.h5.journal is damaged" "out.h5 does not exist" "move the journal away"
cmp -s journal.before out.h5.journal || reasons+=("the journal was changed")
[ ! -e out.h5 ] && [ ! -e out.h5.lock ] || reasons+=("a sweep or lock file appeared")
report journal_damaged_header_refused

# a journal of another study: refused as foreign, not as damaged
new_case
write_study study.toml
interrupt_after 2 TERM
sed -i '1s/^haulsim-journal 1 .*/haulsim-journal 1 0123456789abcdef/' out.h5.journal
cp out.h5.journal journal.before
cp out.h5 file.before
"$HAULSIM" sweep study.toml -o out.h5 --resume -q > resume.out 2> resume.err
rc=$?
[ "$rc" -eq 2 ] || reasons+=("exit status $rc, expected 2")
has resume.err "belongs to a different study or seed" "0123456789abcdef"
cmp -s journal.before out.h5.journal && cmp -s file.before out.h5 || reasons+=("the journal or the file was changed")
report journal_of_another_study

# --- a second writer -------------------------------------------------------------------

new_case
write_study study.toml
start_sweep first study.toml -o out.h5 --threads 1
wait_for 120 "[ \$(records out.h5.journal) -ge 1 ]" || reasons+=("the journal never got a record")
for opt in --resume --overwrite; do
  "$HAULSIM" sweep study.toml -o out.h5 $opt -q > second.out 2> second$opt.err
  rc=$?
  [ "$rc" -eq 2 ] || reasons+=("$opt while a sweep runs: exit status $rc, expected 2")
  has second$opt.err "out.h5 is being written by another haulsim sweep (pid $SWEEP_PID on"
done
finish_sweep "$SWEEP_PID"
[ "$RC" -eq 0 ] || reasons+=("the running sweep exits $RC, expected 0")
cmp=$($T compare "$ROOT/ref.h5" out.h5) || reasons+=("the running sweep's file differs from an undisturbed one: $cmp")
[ ! -e out.h5.lock ] || reasons+=("the lock file is left")
report second_writer_refused

# a stale lock file (from a kill -9) does not block
new_case
write_study study.toml
start_sweep first study.toml -o out.h5 --threads 1
wait_for 120 "[ \$(records out.h5.journal) -ge 1 ]" || reasons+=("the journal never got a record")
kill -9 "$SWEEP_PID"
wait "$SWEEP_PID" 2> /dev/null
[ -e out.h5.lock ] || reasons+=("kill -9 left no lock file (the case tests nothing)")
resume_to_end study.toml
report stale_lock_after_kill_9

# --- an h5py reader holding the file (docs/study.md, "Crash safety and resume") ---------

# hold_open FILE: an h5py reader that keeps FILE open (pid in READER)
hold_open() {
  $PY -c "import h5py, time, sys; f = h5py.File(sys.argv[1], 'r'); open('held', 'w').close(); time.sleep(120)" "$1" &
  READER=$!
  BG+=("$READER")
  wait_for 30 "[ -e held ]" || reasons+=("the reader did not open $1")
}

# an interrupted sweep resumes with a reader open: the file is rebuilt beside it and
# renamed into place (the reader keeps the old copy)
new_case
write_study study.toml
interrupt_after 2 TERM
hold_open out.h5
resume_to_end study.toml
kill "$READER" 2> /dev/null
wait "$READER" 2> /dev/null
report resume_with_a_reader_open_rebuilds

# a finished sweep (no journal) is updated in place: HDF5's lock refuses it while a
# reader holds the file; a clear message, exit 2, the file unchanged, nothing left
new_case
write_study study.toml
"$HAULSIM" sweep study.toml -o out.h5 -q --threads 1 > /dev/null 2>&1
cp out.h5 file.before
hold_open out.h5
"$HAULSIM" sweep study.toml -o out.h5 --resume -q > resume.out 2> resume.err
rc=$?
kill "$READER" 2> /dev/null
wait "$READER" 2> /dev/null
[ "$rc" -eq 2 ] || reasons+=("exit status $rc, expected 2")
has resume.err "out.h5 is open in another program" "close it"
cmp -s file.before out.h5 || reasons+=("the file was changed")
[ ! -e out.h5.journal ] && [ ! -e out.h5.lock ] || reasons+=("a journal or lock file was left")
report resume_of_a_finished_sweep_with_a_reader_open

# --- the journal on a full disk ----------------------------------------------------------

new_case
write_study study.toml 40
mkdir mnt
if mount -t tmpfs -o size=2m tmpfs mnt 2> /dev/null; then
  MOUNTS+=("$CASE_DIR/mnt")
  "$HAULSIM" sweep study.toml -o ref40.h5 -q --threads 2 > /dev/null 2>&1
  start_sweep first study.toml -o mnt/out.h5 --threads 1
  wait_for 120 "[ \$(records mnt/out.h5.journal) -ge 2 ]" || reasons+=("the journal never reached 2 records")
  dd if=/dev/zero of=mnt/filler bs=4096 > /dev/null 2>&1
  finish_sweep "$SWEEP_PID"
  [ "$RC" -eq 4 ] || reasons+=("a full disk: exit status $RC, expected 4")
  has first.err "cannot write the journal mnt/out.h5.journal: No space left on device" "continue with --resume"
  crash_free first.err
  n=$(records mnt/out.h5.journal)
  rm mnt/filler
  mv mnt/out.h5 mnt/out.h5.journal . && rm -f mnt/out.h5.lock
  resume_to_end study.toml "$CASE_DIR/ref40.h5"
  [ "$ALREADY" = "$n" ] || reasons+=("--resume found $ALREADY runs done, the journal had $n records")
  [ "$n" -lt 40 ] || reasons+=("every run was journaled: the disk never filled (the case tests nothing)")
  report journal_full_disk
else
  echo "SKIP journal_full_disk: cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN)"
  cd "$ROOT" || exit 2
fi

echo
if [ "$failures" -ne 0 ]; then
  echo "$failures case(s) failed"
  exit 1
fi
echo "all cases passed"
