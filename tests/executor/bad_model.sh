#!/bin/bash
# A malformed LEARNED_MODEL (wrong state count, NaN weight, unknown action,
# too many behaviours, truncated or garbage bytes) is rejected with a clear
# error and counted; the executor keeps running and takes the next valid one.
# usage: bad_model.sh EXECUTOR PROBE WORKDIR   (LCM_DEFAULT_URL set by ctest)
set -u
EXE=$1 PROBE=$2 WORK=$3
mkdir -p "$WORK"
LOG=$WORK/bad_model.executor.log
"$EXE" --mode evaluate --model-timeout 60 --startup-timeout 60 >"$LOG" 2>&1 </dev/null &
PID=$!
trap 'kill $PID 2>/dev/null' EXIT
fail() { echo "FAIL: $*"; echo "--- executor log"; cat "$LOG"; exit 1; }
"$PROBE" wait EXECUTOR_STATUS 10 || fail "no EXECUTOR_STATUS from the executor"
"$PROBE" bad-models || fail "the executor did not count the malformed models or take the valid one"
kill -0 $PID 2>/dev/null || fail "the executor died"
for reason in "100 policy states" "weight 2 is not finite" "policy\[40\] = 9" \
              "num_behaviours = 17" "malformed learned_model_t"; do
  grep -q "LEARNED_MODEL rejected: .*$reason" "$LOG" || fail "no clear error mentioning '$reason'"
done
kill -TERM $PID
wait $PID
rc=$?
trap - EXIT
[ $rc -eq 0 ] || fail "exit code $rc after SIGTERM (expected 0)"
echo "PASS"
