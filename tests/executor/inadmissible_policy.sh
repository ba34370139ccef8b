#!/bin/bash
# A policy whose table picks actions that are not admissible: each is
# replaced by an admissible one, counted and reported; the evaluation
# finishes and the other behaviour is unaffected.
set -u
TEST=inadmissible_policy
source "$(dirname "$0")/common.sh"
make_expert_model
"$PROBE" spoil-model "$MODEL" "$WORK/$TEST.spoiled.model" || fail "could not write the spoiled model"
start_sim sim --seed 1
OUT=$WORK/$TEST.table
"$EXE" --mode evaluate --model "$WORK/$TEST.spoiled.model" --batches 1 --seed 2 \
       >"$OUT" 2>"$WORK/$TEST.executor.log" </dev/null
rc=$?
cat "$OUT"
[ $rc -eq 0 ] || fail "executor exit code $rc"
[ "$(grep -c -E '^(pick-inspect-place|roll-pick-place) ' "$OUT")" -eq 2 ] || fail "missing rows"
grep -q "not admissible" "$WORK/$TEST.executor.log" || fail "inadmissible actions not reported"
grep -Eq "inadmissible [1-9]" "$WORK/$TEST.executor.log" || fail "inadmissible actions not counted"
echo PASS
