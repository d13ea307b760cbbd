#!/usr/bin/env bash
# `haulsim drive` without a terminal (issue 13):
#  - without --script it refuses (exit 2, a clear message), and bad options and key
#    scripts are refused naming the file, line, value and what is allowed, leaving no
#    record behind;
#  - a scripted drive (headless: no tty, --script) writes a control record, a log and
#    a summary; `haulsim run` with driving.mode = "schedule" replays the record, and the
#    drive's logged speeds, positions, forces and accelerations and its peak forces are
#    bit-identical to the replay's (tests/cli/drive_compare.py);
#  - the demo drive studies/drive/demo_keys.txt runs the whole TDEAS route, stops at the
#    end without overspeed, and replays the same way.
# Usage: bash tests/cli/drive_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_drive.XXXXXX"); trap 'rm -rf "$D"' EXIT
cd "$D" || exit 2
fail=0
pass() { echo "PASS $1"; }
bad() { echo "FAIL $1"; fail=1; }
SC="$SRC/studies/tdeas_case/trip.toml"
PY=/usr/bin/python3

# --- refusals -----------------------------------------------------------------------
"$B" drive "$SC" --record r0.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 2 ] && grep -q "error: drive needs a terminal" err.txt && [ ! -e r0.csv ] \
  && pass "no terminal, no script: refused, exit 2" || { bad "no-tty refusal: rc $rc"; cat err.txt; }

"$B" drive "$SC" --script nosuch.txt --record r1.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 2 ] && grep -q "nosuch.txt: cannot read the key script" err.txt && [ ! -e r1.csv ] \
  && pass "missing key script: exit 2, named" || { bad "missing script: rc $rc"; cat err.txt; }

printf '0 w w\n# a comment\n30 z\n' > badkey.txt
"$B" drive "$SC" --script badkey.txt --record r2.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 2 ] && grep -q "badkey.txt:3: key 'z' is not in the key map; allowed: w (throttle_up)" err.txt \
  && [ -z "$(ls r2* 2>/dev/null)" ] && pass "bad key: exit 2, file and line named, no record" \
  || { bad "bad key: rc $rc"; cat err.txt; ls; }

printf '10 w\n5 s\n' > badtime.txt
"$B" drive "$SC" --script badtime.txt --record r3.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 2 ] && grep -q "badtime.txt:2: time 5 s is before the previous line's" err.txt \
  && pass "decreasing time: exit 2" || { bad "decreasing time: rc $rc"; cat err.txt; }

for s in 0 -3 fast; do
  "$B" drive "$SC" --script badtime.txt --speed-up "$s" < /dev/null > out.txt 2> err.txt; rc=$?
  [ $rc = 2 ] && grep -q -- "--speed-up $s: must be a number" err.txt && pass "--speed-up $s refused" \
    || { bad "--speed-up $s: rc $rc"; cat err.txt; }
done

printf '0 w\n' > ok.txt
"$B" drive "$SC" --script ok.txt --record nodir/r.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 4 ] && grep -q "output directory" err.txt && pass "record in a missing directory: exit 4" \
  || { bad "missing record dir: rc $rc"; cat err.txt; }

# --- a scripted drive replays bit for bit --------------------------------------------
# power, notch back, dynamic brake, an air application and release, the independent
# brake, a full-service application and release, power again, and a quit under power
cat > keys.txt <<'EOT'
0     w w w w w w w w
300   s s s
700   s s s s s
705   e e e e e e
800   m
830   b b
900   r
905   d d
960   i i
990   k k
1000  d d d d
1010  f
1100  r
1160  w w w w
1300  q
EOT
"$B" drive "$SC" --script keys.txt --speed-up max --record drive.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 0 ] && [ -s drive.csv ] && [ -s drive.log.csv ] && [ -s drive.summary.txt ] \
  && pass "scripted drive: record, log and summary written" || { bad "scripted drive: rc $rc"; cat err.txt out.txt; }
grep -q "^# controls recorded by haulsim drive" drive.csv && grep -q "^800,0,0.75,50,0,0$" drive.csv \
  && grep -q "^960,0,0.5,0,0,0.5$" drive.csv && grep -q "^1010,0,0,170,0,0$" drive.csv \
  && pass "record: keys at their script times, handle notch/8, reductions in kPa" || { bad "record content"; cat drive.csv; }
grep -q "trip: stopped (the driver quit)" out.txt && pass "summary says the driver quit" || bad "summary status"
grep -q "^replay: haulsim run .* --set solver.max_time_s=1300 --set driving.mode=schedule --set driving.schedule_file=$D/drive.csv -o drive.trip.h5$" out.txt \
  && pass "summary gives the replay command (a quit: with the drive's end as the time limit)" || { bad "replay command"; grep replay out.txt; }
"$B" run "$SC" -q --set solver.max_time_s=1300 --set driving.mode=schedule --set driving.schedule_file="$D/drive.csv" -o replay.h5 2> err.txt; rc=$?
[ $rc = 0 ] && pass "run replays the record" || { bad "replay: rc $rc"; cat err.txt; }
$PY "$SRC/tests/cli/drive_compare.py" drive.log.csv drive.summary.txt replay.h5 > cmp.txt; rc=$?
[ $rc = 0 ] && grep -q "t = 0 to 1300.0 s" cmp.txt && pass "replay bit-identical to the drive: $(cat cmp.txt)" \
  || { bad "replay differs"; cat cmp.txt; }

# --- the demo drive: the whole route -------------------------------------------------
"$B" drive "$SC" --script "$SRC/studies/drive/demo_keys.txt" --speed-up max --record demo.csv < /dev/null > out.txt 2> err.txt; rc=$?
[ $rc = 0 ] && grep -q "trip: stopped (arrived: the train stands within 2 km of the route end)" out.txt \
  && grep -q "max overspeed 0.0 km/h" out.txt && pass "demo drive: the whole route, stopped at the end, no overspeed" \
  || { bad "demo drive: rc $rc"; cat err.txt out.txt; }
"$B" run "$SC" -q --set driving.mode=schedule --set driving.schedule_file="$D/demo.csv" -o demo_replay.h5 2> err.txt; rc=$?
$PY "$SRC/tests/cli/drive_compare.py" demo.log.csv demo.summary.txt demo_replay.h5 > cmp.txt; rc2=$?
[ $rc = 0 ] && [ $rc2 = 0 ] && pass "demo replay bit-identical: $(cat cmp.txt)" || { bad "demo replay: rc $rc / $rc2"; cat cmp.txt err.txt; }

exit $fail
