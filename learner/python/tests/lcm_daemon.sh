#!/usr/bin/env bash
# Python on the bus: 32 demonstrations of the two onion behaviours are sent to
# memtirl-learner, then examples/lcm_learn_request.py (signed LEARN_REQUEST,
# verified LEARNER_STATUS and LEARNED_MODEL) must get a model with 2 behaviours;
# with a wrong key it must refuse the daemon's statuses (bad_mac), so it
# never sends its request, and time out (75).
#   lcm_daemon.sh BIN PORT SRC VENV_PYTHON PYTHONPATH
set -euo pipefail
BIN="$1" PORT="$2" SRC="$3" PY="$4"
export PYTHONPATH="$5"
URL="udpm://239.255.76.67:${PORT}?ttl=0"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/memtirl-py-lcm.XXXXXX")"
DAEMON=""
cleanup() {
  local rc=$?
  [ -n "$DAEMON" ] && kill "$DAEMON" 2>/dev/null && wait "$DAEMON" 2>/dev/null || true
  [ $rc -ne 0 ] && cat "$WORK/daemon.log" 2>/dev/null || true
  rm -rf "$WORK"
  exit $rc
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$BIN/memtirl-bus-key" "$WORK/key" >/dev/null
"$BIN/memtirl-bus-key" "$WORK/other.key" >/dev/null
export MEMTIRL_KEY_FILE="$WORK/key"
"$BIN/memtirl-learner" --lcm-url "$URL" --store "$WORK/store" >"$WORK/daemon.log" 2>&1 &
DAEMON=$!
"$BIN/learner_test_tool" wait-status --url "$URL" --timeout 10 >/dev/null || fail "no first status from the daemon"
"$BIN/learner_test_tool" publish --url "$URL" --n 32 --experts "$SRC/config/experts.ini" --seed 5
"$BIN/learner_test_tool" wait-status --url "$URL" --held 32 --timeout 10 || fail "the demonstrations were not held"

rc=0
"$PY" "$SRC/learner/python/examples/lcm_learn_request.py" --lcm-url "$URL" --method memtirl --timeout 120 \
  >"$WORK/out.txt" 2>&1 || rc=$?
cat "$WORK/out.txt"
[ $rc -eq 0 ] || fail "lcm_learn_request.py exited $rc"
grep -q "OK, 2 behaviours, 32 demonstrations" "$WORK/out.txt" || fail "no 2-behaviour model"

rc=0
"$PY" "$SRC/learner/python/examples/lcm_learn_request.py" --lcm-url "$URL" --key-file "$WORK/other.key" \
  --timeout 3 >"$WORK/bad.txt" 2>&1 || rc=$?
[ $rc -eq 75 ] || fail "wrong key: expected exit 75, got $rc: $(cat "$WORK/bad.txt")"
grep -q "bad_mac" "$WORK/bad.txt" || fail "wrong key: the daemon's status was not refused as bad_mac"
echo PASS
