#!/usr/bin/env bash
# Every study TOML of studies/slack_preload and studies/brake_delay loads, passes the
# check before any run (which covers every parameter and the Saltelli base count), and
# its first run succeeds. haulsim sweep has no dry-run option, so each study runs only
# its first run: --shard 1/RUNS with RUNS = samples x (parameters + 2).
# Usage: bash tests/cli/studies_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_studies.XXXXXX"); trap 'rm -rf "$D"' EXIT
fail=0
for t in "$SRC"/studies/slack_preload/*.toml "$SRC"/studies/brake_delay/*.toml; do
  rel=${t#"$SRC"/}
  P=$(grep -c '^\[\[parameter\]\]' "$t")
  N=$(sed -n 's/^samples = \([0-9]*\).*/\1/p' "$t")
  RUNS=$((N * (P + 2)))
  out="$D/$(echo "$rel" | tr '/' '_').h5"
  if ! "$B" sweep "$t" --shard "1/$RUNS" -o "$out" -q --threads 1 2> "$D/err"; then
    echo "FAIL $rel: sweep exited non-zero"; cat "$D/err"; fail=1; continue
  fi
  line=$("$B" stats "$out" 2>&1 | head -1)
  case "$line" in
    *"$RUNS runs (saltelli), 1 done, 0 failed"*) echo "PASS $rel ($line)";;
    *) echo "FAIL $rel: $line"; fail=1;;
  esac
done
exit $fail
