#!/usr/bin/env bash
# 20 kill -9s at random moments while demonstrations arrive and models are
# learned and stored: after every restart the daemon holds at least every
# demonstration any status had counted, and over the whole run no model id
# names two different models. KILL_SEED=N repeats a run's kill times;
# KILLS=N (default 20) sets how many. The publisher takes a new sender id
# every 20 kills and sends 200/s (75/s above 40 kills), so that neither its
# per-sender share (10,000) nor the store's maximum (20,000) is reached and
# every kill lands while demonstrations are still being acknowledged.
source "$(dirname "$0")/common.sh"
SEED=${KILL_SEED:-$$}
RANDOM=$SEED
echo "kill seed $SEED"

# The watchers run until the end (cleanup stops them); a loaded machine makes
# a round take several seconds, so no fixed duration is safe.
"$TOOL" watch-models --url "$URL" --out "$WORK/models" --duration 86400 --ready-file "$WORK/models.ready" &
WATCH_MODELS=$!
BG_PIDS+=($WATCH_MODELS)
"$TOOL" watch-status --url "$URL" --out "$WORK/counts" --duration 86400 &
WATCH_STATUS=$!
BG_PIDS+=($WATCH_STATUS)
while [ ! -e "$WORK/models.ready" ]; do sleep 0.05; done

start_daemon daemon0
"$TOOL" publish --url "$URL" --n 200 --first-id 1 --experts "$EXPERTS" --seed 1 >/dev/null
"$TOOL" wait-status --url "$URL" --held 200 --timeout 10 >/dev/null || fail "200 not held"
KILLS=${KILLS:-20}
RATE=$((KILLS > 40 ? 75 : 200))
# A steady stream for the whole loop (demonstrations sent while the daemon is
# dead are simply not acknowledged), from sender 2, 3, ... (20 kills each).
PUB=""
start_publisher() {
  [ -n "$PUB" ] && { kill "$PUB" 2>/dev/null || true; wait "$PUB" 2>/dev/null || true; }
  "$TOOL" publish --url "$URL" --n 100000 --first-id $((1001 + 100000 * $1)) --rate "$RATE" \
    --sender $((2 + $1)) --experts "$EXPERTS" --seed $((2 + $1)) >/dev/null &
  PUB=$!
  BG_PIDS+=($PUB)
}

max_held=200
kills=0
for i in $(seq 1 "$KILLS"); do
  [ $(((i - 1) % 20)) -eq 0 ] && start_publisher $(((i - 1) / 20))
  # A learning request most rounds, so that kills also land while a model is stored.
  # (MaxEnt learns in milliseconds, so several models are stored per round.)
  for _ in $(seq 1 $((RANDOM % 4))); do
    "$BIN/memtirl" learn --method maxent --max-iterations $((1 + RANDOM % 20)) --lcm-url "$URL" >/dev/null 2>&1 || true
  done
  sleep "0.$((RANDOM % 9 + 1))$((RANDOM % 10))"
  kill -9 "$DAEMON_PID"
  wait "$DAEMON_PID" 2>/dev/null || true
  DAEMON_PID=""
  kills=$((kills + 1))
  sleep 0.3 # let the watcher write the last status it heard
  read -r held_before _ <"$WORK/counts"
  [ "$held_before" -gt "$max_held" ] && max_held=$held_before
  start_daemon "daemon$i"
  "$TOOL" wait-status --url "$URL" --timeout 5 >"$WORK/after.txt" || fail "no status after restart $i"
  held_after=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/after.txt")
  echo "kill $i: acknowledged at least $max_held, held after restart $held_after"
  [ "$held_after" -ge "$max_held" ] || fail "kill $i lost acknowledged demonstrations ($max_held before, $held_after after)"
  grep -q "DEGRADED" "$WORK/daemon$i.log" && fail "kill $i left damage in the middle of the store"
  max_held=$held_after
done
kill "$PUB" 2>/dev/null || true
[ "$max_held" -gt 200 ] || fail "no demonstration was acknowledged during the loop"
# One last run to the end, then the whole record of models.
"$BIN/memtirl" learn --method maxent --max-iterations 3 --wait --timeout 60 --lcm-url "$URL" >/dev/null || fail "final learning failed"
stop_daemon
sleep 0.3
kill -0 "$WATCH_MODELS" 2>/dev/null && kill -0 "$WATCH_STATUS" 2>/dev/null || fail "a watcher stopped before the end"
"$TOOL" check-models --file "$WORK/models" --min-models 10 || fail "a model id named two models after $kills kills"
echo "PASS: $kills kill -9s, 0 acknowledged demonstrations lost ($max_held held at the end), 0 model ids reused"
