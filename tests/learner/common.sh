# Shared by the learner integration tests: sourced with BIN PORT SRC as $1 $2 $3.
# Each test runs its own daemon on its own LCM port with a fresh store, and
# kills only the processes it started.
set -euo pipefail
BIN="$1"
PORT="$2"
SRC="$3"
URL="udpm://239.255.76.67:${PORT}?ttl=0"
EXPERTS="$SRC/config/experts.ini"
TOOL="$BIN/learner_test_tool"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/memtirl-learner-it.XXXXXX")"
STORE="$WORK/store"
DAEMON_PID=""
BG_PIDS=()

cleanup() {
  local rc=$?
  for p in "${BG_PIDS[@]}" $DAEMON_PID; do
    kill "$p" 2>/dev/null || true
  done
  for p in "${BG_PIDS[@]}" $DAEMON_PID; do
    wait "$p" 2>/dev/null || true
  done
  if [ $rc -ne 0 ]; then
    echo "--- daemon log ---"
    cat "$WORK"/daemon*.log 2>/dev/null || true
  fi
  rm -rf "$WORK"
  exit $rc
}
trap cleanup EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }

# start_daemon LOGNAME [extra options]: starts memtirl-learner and waits for
# its first LEARNER_STATUS (never a sleep).
start_daemon() {
  local log="$WORK/$1.log"
  shift
  "$BIN/memtirl-learner" --lcm-url "$URL" --store "$STORE" "$@" >"$log" 2>&1 &
  DAEMON_PID=$!
  "$TOOL" wait-status --url "$URL" --timeout 10 >/dev/null || fail "no first status from the daemon"
}

stop_daemon() {
  kill -TERM "$DAEMON_PID"
  local rc=0
  wait "$DAEMON_PID" || rc=$?
  DAEMON_PID=""
  [ $rc -eq 0 ] || fail "daemon exited with $rc on SIGTERM"
}
