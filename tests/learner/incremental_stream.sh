#!/usr/bin/env bash
# Incremental mode (docs/learner-daemon.md, "Incremental mode"): a daemon
# started with --incremental learns as the demonstrations arrive. 64 of the
# two published behaviours, then a third (learner/tests/data/three_behaviours.ini)
# 16 at a time: the first model with 80 demonstrations (16 of the third) has
# three behaviours; every model after the first is warm-started from its
# predecessor and says so (parent, demonstrations added); memtirl status shows
# the mode and the last change; a LEARN_REQUEST with incremental OFF stops it.
source "$(dirname "$0")/common.sh"
THREE="$SRC/learner/tests/data/three_behaviours.ini"

start_daemon daemon --experts "$THREE" --evaluate-labels --incremental --incremental-every 16
"$TOOL" publish --url "$URL" --n 64 --labels --experts "$EXPERTS" --seed 5 --first-id 1
"$TOOL" wait-model --url "$URL" --timeout 150 --min-demos 64 --ok >"$WORK/m64.txt" ||
  fail "no model of all 64 demonstrations: $(cat "$WORK/m64.txt")"
cat "$WORK/m64.txt"
grep -q "behaviours=2 demos=64" "$WORK/m64.txt" || fail "the model of 64 does not have 2 behaviours"

found=""
for round in 1 2; do
  n=$((64 + 16 * round))
  "$TOOL" wait-model --url "$URL" --timeout 150 --min-demos "$n" --ok --ile --ready-file "$WORK/ready$round" \
    >"$WORK/m$n.txt" &
  CHECK=$!
  BG_PIDS+=($CHECK)
  while [ ! -e "$WORK/ready$round" ]; do sleep 0.05; done
  "$TOOL" publish --url "$URL" --n 16 --labels --experts "$THREE" --only 2 --seed $((10 + round)) \
    --first-id $((n - 15))
  wait $CHECK || fail "no model of $n demonstrations: $(cat "$WORK/m$n.txt")"
  cat "$WORK/m$n.txt"
  grep -q "demos=$n .* update=1 parent=[1-9][0-9]* added=16 " "$WORK/m$n.txt" ||
    fail "the model of $n is not a warm update with 16 added"
  if [ -z "$found" ] && grep -q "behaviours=3 " "$WORK/m$n.txt"; then found=$((16 * round)); fi
done
[ -n "$found" ] || fail "the third behaviour was not found within 32 of its demonstrations"
echo "third behaviour found after $found of its demonstrations"
[ "$found" -eq 16 ] || fail "the third behaviour took $found demonstrations (expected 16: one update)"
grep -q "b_added=1 " "$WORK/m80.txt" || fail "the model that found it does not report a behaviour added"

"$BIN/memtirl" status --lcm-url "$URL" --window 1.5 >"$WORK/status.txt" || fail "memtirl status heard nothing"
cat "$WORK/status.txt"
grep -q "incremental: on, every 16 new demonstrations; 0 new since the last model" "$WORK/status.txt" ||
  fail "status does not show incremental mode"
grep -q "last model: learned incremental, warm-started; against parent model [0-9]*: 16 demonstrations added" \
  "$WORK/status.txt" || fail "status does not show the last model's change"

# incremental OFF: this request is answered, and no update follows new demonstrations.
"$BIN/memtirl" learn --method memtirl --incremental off --wait --timeout 120 --lcm-url "$URL" >"$WORK/off.txt" ||
  fail "the request with --incremental off failed"
grep -q "learned on request; against parent model" "$WORK/off.txt" || fail "the CLI does not print the lineage"
"$TOOL" publish --url "$URL" --n 16 --labels --experts "$THREE" --only 2 --seed 30 --first-id 200
"$TOOL" wait-status --url "$URL" --held 112 --timeout 10 >/dev/null || fail "the 16 were not held"
sleep 2 # an update would have started at once; give it the time to show
"$BIN/memtirl" status --lcm-url "$URL" --window 1.5 >"$WORK/status2.txt" || fail "memtirl status heard nothing"
grep -q "incremental: off; 16 demonstrations new since the last model" "$WORK/status2.txt" ||
  fail "incremental off did not stop the updates: $(cat "$WORK/status2.txt")"
stop_daemon
echo PASS
