#!/bin/bash
# The simulator is killed and restarted during an expert run: the executor
# notices, waits for it, recovers and finishes, and reports the interruption.
# Every demonstration published is still a valid MDP trajectory.
set -u
TEST=sim_restart
source "$(dirname "$0")/common.sh"
N=6
make_expert_model
start_sim sim1 --seed 21
"$PROBE" demos $N 600 >"$WORK/$TEST.probe.out" 2>"$WORK/$TEST.probe.log" &
PROBE_PID=$!
PIDS+=($PROBE_PID)
"$EXE" --mode expert --model "$MODEL" --episodes $N --seed 7 --sim-timeout 2 \
       --recover-timeout 60 --verbose >"$WORK/$TEST.executor.log" 2>&1 </dev/null &
EXE_PID=$!
PIDS+=($EXE_PID)
"$PROBE" wait DEMONSTRATION 300 || fail "no first demonstration"
kill -KILL $SIM_PID
wait $SIM_PID 2>/dev/null
# a deliberate outage longer than --sim-timeout
sleep 4
kill -0 $EXE_PID 2>/dev/null || fail "the executor exited while the simulator was down"
start_sim sim2 --seed 22
wait $EXE_PID
rc=$?
[ $rc -eq 0 ] || fail "executor exit code $rc"
wait $PROBE_PID
prc=$?
cat "$WORK/$TEST.probe.out"
[ $prc -eq 0 ] || fail "demonstrations missing, invalid or unlabelled after the restart"
grep -q "simulator lost" "$WORK/$TEST.executor.log" || fail "the interruption was not reported"
grep -Eq "simulator restarts [1-9]" "$WORK/$TEST.executor.log" || fail "the interruption was not counted"
echo PASS
