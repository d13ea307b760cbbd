# Shared by the CLI tests that read trip files with Debian's Python. Source it after
# `set -uo pipefail`, then call cli_setup.
#
# cli_setup HAULSIM SOURCE_DIR MODULE...: sets HS, SRC, PY (/usr/bin/python3), fail=0
# and TMP (a new directory, removed at exit). When PY cannot import every MODULE the
# test is skipped: it prints SKIP and exits 0.
cli_setup() {
  HS=$1
  SRC=$2
  shift 2
  PY=/usr/bin/python3
  local modules
  modules=$(IFS=,; echo "$*")
  if ! "$PY" -c "import $modules" 2>/dev/null; then
    echo "SKIP: $PY lacks one of: $modules"; exit 0
  fi
  fail=0
  TMP=$(mktemp -d)
  trap 'rm -rf "$TMP"' EXIT
}
pass() { echo "ok: $1"; }
bad() { echo "FAIL: $1"; fail=1; }
