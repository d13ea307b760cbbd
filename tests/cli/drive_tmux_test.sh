#!/usr/bin/env bash
# `haulsim drive` at a terminal, under tmux (issue 13). On a tmux server of its own:
#  - a 120 x 40 window: the desk comes up with notch 0/8 and 0.0 km/h and the key map;
#    after w w w w the throttle reads notch 4/8 and the speed rises; s s brings it to
#    2/8; e is refused while the throttle is open (a note, no change); p pauses (the
#    clock stops) and p resumes; q quits with exit 0, the summary, and a record holding
#    notches 4 and 2;
#  - a 60 x 20 window: a clear "too small" message and nothing else; the drive waits;
#    when the window grows to 120 x 40 the desk appears; q quits with exit 0;
#  - at x100000 the screen says CANNOT KEEP UP;
#  - a --script drive on the screen writes the same record and log as headless.
# Skips (exit 77) without tmux.
# Usage: bash tests/cli/drive_tmux_test.sh BUILD/haulsim SOURCE_DIR
set -u
command -v tmux > /dev/null || { echo "SKIP: tmux is not installed (scripts/setup.sh installs it)"; exit 77; }
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_drive_tmux.XXXXXX")
SOCK="haulsim_drive_test_$$"
T() { tmux -L "$SOCK" -f /dev/null "$@"; }
trap 'T kill-server 2> /dev/null; rm -rf "$D"' EXIT
cd "$D" || exit 2
fail=0
pass() { echo "PASS $1"; }
bad() { echo "FAIL $1"; fail=1; }
SC="$SRC/studies/tdeas_case/trip.toml"

# wait_for SESSION REGEX [SECONDS]: until the pane shows REGEX; the pane is left in screen.txt
wait_for() {
  local s=$1 re=$2 n=$(( ${3:-15} * 10 ))
  for ((k = 0; k < n; ++k)); do
    T capture-pane -p -t "$s" > screen.txt 2> /dev/null
    grep -Eq -- "$re" screen.txt && return 0
    sleep 0.1
  done
  return 1
}
# wait_rc NAME: until the drive in that session has exited (its code in NAME.rc)
wait_rc() {
  for ((k = 0; k < 150; ++k)); do [ -s "$D/$1.rc" ] && return 0; sleep 0.1; done
  return 1
}
speed() { sed -n 's/^ SPEED *\([0-9.]*\) km\/h.*/\1/p' screen.txt | head -1; }
clock() { sed -n 's/.* t \([0-9:.]*\)  x.*/\1/p' screen.txt | head -1; }
# drive on the pane (stdin and stdout the terminal), its exit code kept in NAME.rc
start() {
  local name=$1 x=$2 y=$3
  T new-session -d -s "$name" -x "$x" -y "$y" \
    "cd '$D'; TERM=xterm-256color '$B' drive '$SC' --speed-up 20 --record '$D/$name.csv'; echo \$? > '$D/$name.rc'; sleep 60"
}

# --- the desk ------------------------------------------------------------------------
start desk 120 40
if wait_for desk "THROTTLE +notch 0/8" 20; then
  pass "desk drawn: throttle notch 0/8"
  grep -q "^ SPEED  *0.0 km/h" screen.txt && pass "speed 0.0 km/h at the start" || { bad "start speed"; cat screen.txt; }
  grep -q "^ KEYS" screen.txt && grep -q "q quit" screen.txt && grep -q "w throttle up" screen.txt \
    && pass "key map on screen" || { bad "key map"; cat screen.txt; }
else
  bad "no desk on the screen"; cat screen.txt
fi
T send-keys -t desk w w w w
wait_for desk "THROTTLE +notch 4/8" 5 && pass "w w w w: notch 4/8" || { bad "notch after w w w w"; cat screen.txt; }
sleep 3  # 60 simulated seconds at x20
T capture-pane -p -t desk > screen.txt
v=$(speed)
awk -v v="$v" 'BEGIN { exit !(v > 1.0) }' && pass "speed rises under power: $v km/h" || { bad "speed did not rise: '$v'"; cat screen.txt; }
T capture-pane -p -e -t desk | grep -q $'\e\\[32m' && pass "colours on the screen (green bars)" || bad "no colours"
T send-keys -t desk s s
wait_for desk "THROTTLE +notch 2/8" 5 && pass "s s: notch 2/8" || { bad "notch after s s"; cat screen.txt; }
T send-keys -t desk e
wait_for desk "note: throttle is open" 5 && grep -q "DYN BRAKE  notch 0/8" screen.txt \
  && pass "e refused while the throttle is open" || { bad "interlock"; cat screen.txt; }
T send-keys -t desk p
if wait_for desk "PAUSED" 5; then
  # the physics stops at its next driver action (0.5 s simulated, 25 ms wall here)
  sleep 0.5; T capture-pane -p -t desk > screen.txt
  c1=$(clock); sleep 1.5; T capture-pane -p -t desk > screen.txt; c2=$(clock)
  [ -n "$c1" ] && [ "$c1" = "$c2" ] && pass "p pauses: the clock stays at $c1" || bad "paused clock moved: $c1 -> $c2"
else
  bad "p: no PAUSED"; cat screen.txt
fi
T send-keys -t desk p
wait_for desk "RUNNING" 5 && pass "p resumes" || { bad "no resume"; cat screen.txt; }
T send-keys -t desk q
if wait_rc desk; then
  [ "$(cat "$D/desk.rc")" = 0 ] && pass "q: exit 0" || bad "q: exit $(cat "$D/desk.rc")"
  T capture-pane -p -t desk -S -60 > screen.txt
  grep -q "trip: stopped (the driver quit)" screen.txt && grep -q "replay: haulsim run" screen.txt \
    && pass "summary with the replay command" || { bad "summary"; cat screen.txt; }
  grep -q ",0.5,0,0,0,0$" desk.csv && grep -q ",0.25,0,0,0,0$" desk.csv \
    && pass "record holds notch 4 and notch 2" || { bad "record"; cat desk.csv; }
else
  bad "q did not end the drive"
fi

# --- too small -----------------------------------------------------------------------
start small 60 20
if wait_for small "terminal is too small" 20; then
  grep -q "it is 60 x 20; the desk needs at least 100 x 35" screen.txt && pass "small window: a clear message" \
    || { bad "small message"; cat screen.txt; }
  grep -q "THROTTLE\|SPEED\|COUPLERS" screen.txt && { bad "desk drawn into a small window"; cat screen.txt; } \
    || pass "nothing else drawn"
  [ "$(awk 'length > 60' screen.txt | wc -l)" = 0 ] && pass "no line wider than the window" || bad "wide lines"
else
  bad "no too-small message"; cat screen.txt
fi
T resize-window -t small -x 120 -y 40
wait_for small "THROTTLE +notch 0/8" 10 && grep -q "t 0:00:00.0" screen.txt \
  && pass "grown to 120 x 40: the desk appears, the drive waited at t = 0" || { bad "after resize"; cat screen.txt; }
T send-keys -t small q
wait_rc small && [ "$(cat "$D/small.rc")" = 0 ] && pass "q: exit 0" || bad "small: exit $(cat "$D/small.rc" 2>/dev/null)"

# --- a machine that cannot keep up says so ------------------------------------------
printf '0 w w w w w w w w\n' > power.txt  # a moving train costs the machine more than x100000
T new-session -d -s behind -x 120 -y 40 \
  "cd '$D'; TERM=xterm-256color '$B' drive '$SC' --script power.txt --speed-up 100000 --record '$D/behind.csv'; echo \$? > '$D/behind.rc'; sleep 60"
wait_for behind "CANNOT KEEP UP: running at x[0-9.]+" 15 && pass "x100000: the screen says it cannot keep up" \
  || { bad "no CANNOT KEEP UP"; cat screen.txt; }
T send-keys -t behind q
wait_rc behind && [ "$(cat "$D/behind.rc")" = 0 ] && pass "q: exit 0" || bad "behind: exit $(cat "$D/behind.rc" 2>/dev/null)"

# --- a scripted drive on the screen equals the same drive headless --------------------
printf '0 w w w w w w\n200 s s s s s s\n205 e e e\n400 m\n500 q\n' > keys.txt
T new-session -d -s scripted -x 120 -y 40 \
  "cd '$D'; TERM=xterm-256color '$B' drive '$SC' --script keys.txt --speed-up max --record '$D/scripted.csv'; echo \$? > '$D/scripted.rc'; sleep 60"
"$B" drive "$SC" --script keys.txt --speed-up max --record headless.csv < /dev/null > /dev/null 2>&1
if wait_rc scripted; then
  [ "$(cat "$D/scripted.rc")" = 0 ] && cmp -s scripted.csv headless.csv && cmp -s scripted.log.csv headless.log.csv \
    && pass "scripted drive on the screen: record and log identical to the headless drive" \
    || { bad "screen and headless drives differ (rc $(cat "$D/scripted.rc"))"; diff scripted.csv headless.csv | head; }
else
  bad "scripted drive on the screen did not end"
fi

exit $fail
