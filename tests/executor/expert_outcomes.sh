#!/bin/bash
# Evaluating the experts' own policies through the executor (LCM, real
# simulator, 3 batches of 8 onions per behaviour) reproduces the expert
# outcomes of the simulator calibration (docs/simulator.md): pick-inspect-place
# bins (almost) only blemished onions but leaves most of them, roll-pick-place
# bins more of them at the price of false positives.
set -u
TEST=expert_outcomes
source "$(dirname "$0")/common.sh"
make_expert_model
start_sim sim --seed 1
OUT=$WORK/$TEST.table
"$PROBE" outcomes 2 600 >"$WORK/$TEST.outcomes" 2>"$WORK/$TEST.probe.log" &
PROBE_PID=$!
PIDS+=($PROBE_PID)
"$EXE" --mode evaluate --model "$MODEL" --batches 3 --seed 4 --verbose >"$OUT" \
       2>"$WORK/$TEST.executor.log" </dev/null
rc=$?
cat "$OUT"
[ $rc -eq 0 ] || fail "executor exit code $rc"
wait $PROBE_PID || fail "no SORT_OUTCOME for each behaviour"
# the published outcomes are the printed table
for b in pick-inspect-place roll-pick-place; do
  pub=$(grep "^$b " "$WORK/$TEST.outcomes")
  printed=$(grep "^$b " "$OUT" | awk '{print $1, $2, $3, $4, $5}')
  [ "$pub" = "$printed" ] || fail "SORT_OUTCOME '$pub' differs from the table '$printed'"
done
row() { grep "^$1 " "$OUT"; }
read -r _ PTP PFP PFN PTN _ <<<"$(row pick-inspect-place)"
read -r _ RTP RFP RFN RTN _ <<<"$(row roll-pick-place)"
[ -n "${PTP:-}" ] && [ -n "${RTP:-}" ] || fail "missing rows"
[ $((PTP + PFP + PFN + PTN)) -eq 24 ] || fail "pick-inspect-place did not see 24 onions"
[ $((RTP + RFP + RFN + RTN)) -eq 24 ] || fail "roll-pick-place did not see 24 onions"
# Paper: PIP (4,0,8,12), RPP (8,4,4,8); the tolerances cover one seed's spread.
[ "$PFP" -le 1 ] || fail "pick-inspect-place binned $PFP good onions"
[ "$PTP" -ge 1 ] && [ "$PTP" -le 8 ] || fail "pick-inspect-place TP $PTP outside 1..8"
[ "$RTP" -ge 4 ] && [ "$RTP" -le 12 ] || fail "roll-pick-place TP $RTP outside 4..12"
[ "$RFP" -ge 1 ] && [ "$RFP" -le 8 ] || fail "roll-pick-place FP $RFP outside 1..8"
[ "$RTP" -gt "$PTP" ] || fail "roll-pick-place should find more blemished onions"
echo PASS
