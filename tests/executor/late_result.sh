#!/bin/bash
# ARM_RESULTs that come later than --result-timeout: each wait ends at its
# deadline, the late result is ignored (its command_id is no longer
# pending), the timeout is counted, and the evaluation still finishes.
set -u
TEST=late_result
source "$(dirname "$0")/common.sh"
make_expert_model
start_sim sim --seed 1
OUT=$WORK/$TEST.table
timeout 300 "$EXE" --mode evaluate --model "$MODEL" --batches 1 --seed 2 --result-timeout 0.02 \
       >"$OUT" 2>"$WORK/$TEST.executor.log" </dev/null
rc=$?
cat "$OUT"
[ $rc -eq 0 ] || fail "executor exit code $rc"
[ "$(grep -c -E '^(pick-inspect-place|roll-pick-place) ' "$OUT")" -eq 2 ] || fail "missing rows"
grep -q "no ARM_RESULT for command" "$WORK/$TEST.executor.log" || fail "late results not reported"
grep -Eq "result timeouts [1-9]" "$WORK/$TEST.executor.log" || fail "late results not counted"
echo PASS
