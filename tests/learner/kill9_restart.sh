#!/usr/bin/env bash
# kill -9 during learning and during an ingest burst; the restart has every
# demonstration the status had counted as accepted, re-publishes the last
# model, and a new request succeeds.
source "$(dirname "$0")/common.sh"

start_daemon daemon1
"$TOOL" publish --url "$URL" --n 64 --experts "$EXPERTS" --seed 11
"$TOOL" wait-status --url "$URL" --held 64 --timeout 10 || fail "64 not held"
"$BIN/memtirl" learn --method memtirl --wait --timeout 120 --lcm-url "$URL" >"$WORK/first.txt" || fail "first learn failed"
"$TOOL" publish --url "$URL" --n 2000 --first-id 1001 --rate 5000 --experts "$EXPERTS" --seed 12
"$TOOL" wait-status --url "$URL" --held 2064 --timeout 10 || fail "2064 not held"

# Follow the accepted count, start a long run, keep demonstrations coming, kill -9.
"$TOOL" watch-status --url "$URL" --out "$WORK/counts" --duration 60 &
WATCH=$!
BG_PIDS+=($WATCH)
# DPM-BIRL with far more sweeps than needed: still learning at the kill on any machine.
"$BIN/memtirl" learn --method dpmbirl --max-iterations 100000 --seed 3 --lcm-url "$URL" 2>/dev/null
"$TOOL" wait-status --url "$URL" --state learning --timeout 10 >/dev/null || fail "learning did not start"
"$TOOL" publish --url "$URL" --n 3000 --first-id 100001 --rate 3000 --experts "$EXPERTS" --seed 13 >/dev/null &
PUB=$!
BG_PIDS+=($PUB)
"$TOOL" wait-status --url "$URL" --state learning --timeout 10 >/dev/null || fail "not learning at the kill"
kill -9 "$DAEMON_PID"
wait "$DAEMON_PID" 2>/dev/null || true
DAEMON_PID=""
sleep 0.3 # let the watcher write the last status it heard
read -r held_before accepted_before <"$WORK/counts"
echo "before kill -9: held $held_before"
[ "$held_before" -ge 2064 ] || fail "the watcher saw too few ($held_before)"
kill "$WATCH" 2>/dev/null || true
wait "$PUB" 2>/dev/null || true

# Restart: the last model comes back first, then every counted demonstration.
"$TOOL" wait-model --url "$URL" --timeout 20 --ok --behaviours 2 --ready-file "$WORK/ready" >"$WORK/served.txt" &
SERVED=$!
BG_PIDS+=($SERVED)
while [ ! -e "$WORK/ready" ]; do sleep 0.05; done
start_daemon daemon2
wait $SERVED || fail "the last model was not re-published after the restart"
cat "$WORK/served.txt"
"$TOOL" wait-status --url "$URL" --timeout 5 >"$WORK/after.txt" || fail "no status after restart"
held_after=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/after.txt")
echo "after restart: held $held_after"
[ "$held_after" -ge "$held_before" ] || fail "lost accepted demonstrations: $held_before before, $held_after after"

rc=0
"$BIN/memtirl" learn --method memtirl --max-iterations 20 --wait --timeout 180 --lcm-url "$URL" >"$WORK/new.txt" || rc=$?
head -1 "$WORK/new.txt"
[ $rc -eq 0 ] || fail "a new request after the restart exited $rc"
"$TOOL" wait-status --url "$URL" --timeout 5 >"$WORK/final.txt" || fail "no status"
held_final=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/final.txt")
stop_daemon

# A torn tail (half a record after the last good one) is reported and cut off.
good_size=$(stat -c %s "$STORE/store.log")
head -c 100 "$STORE/store.log" | tail -c 37 >>"$STORE/store.log"
start_daemon daemon3
"$TOOL" wait-status --url "$URL" --timeout 5 --held "$held_final" --error-contains "store:" >"$WORK/repaired.txt" \
  || fail "the torn tail was not reported in last_error, or demonstrations were lost"
[ "$(stat -c %s "$STORE/store.log")" -eq "$good_size" ] || fail "the torn tail was not cut off"
ls "$STORE"/store.log.corrupt-* >/dev/null || fail "the cut bytes were not saved"
grep -q "cut 37 bytes" "$WORK/daemon3.log" || fail "no report on stderr"
stop_daemon
echo PASS
