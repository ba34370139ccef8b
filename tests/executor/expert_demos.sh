#!/bin/bash
# Expert mode produces N demonstrations whose every step is an admissible
# action and a transition the MDP allows, each with its label.
set -u
TEST=expert_demos
source "$(dirname "$0")/common.sh"
N=8
make_expert_model
start_sim sim --seed 11
"$PROBE" demos $N 600 >"$WORK/$TEST.probe.out" 2>"$WORK/$TEST.probe.log" &
PROBE_PID=$!
PIDS+=($PROBE_PID)
# 20 steps: the stream of batches no longer cuts episodes short, and eight
# full 50-step ones took 222 s here.
"$EXE" --mode expert --model "$MODEL" --experts "$EXPERTS" --episodes $N --seed 5 --steps 20 \
       --verbose >"$WORK/$TEST.executor.log" 2>&1 </dev/null
rc=$?
[ $rc -eq 0 ] || fail "executor exit code $rc"
wait $PROBE_PID
prc=$?
cat "$WORK/$TEST.probe.out"
[ $prc -eq 0 ] || fail "demonstrations missing, invalid or unlabelled"
grep -q "behaviours 0:[0-9]* 1:[0-9]*" "$WORK/$TEST.probe.out" || fail "the two behaviours did not interleave"
echo PASS
