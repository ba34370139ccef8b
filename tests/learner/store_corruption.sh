#!/usr/bin/env bash
# Damage in the middle of the store: the restart reads every record around
# the damage, reports DEGRADED with the count of lost records (held + lost =
# everything acknowledged), saves the damaged bytes aside, keeps accepting,
# and never hands out a model id again, also after the tail with the newest
# model is cut off; then ROUNDS (default 5) more rounds of damage at random
# places (CORRUPT_SEED repeats them).
source "$(dirname "$0")/common.sh"

# Until the end (cleanup stops it): on a loaded machine no fixed duration is safe.
"$TOOL" watch-models --url "$URL" --out "$WORK/models" --duration 86400 --ready-file "$WORK/models.ready" &
WATCH_MODELS=$!
BG_PIDS+=($WATCH_MODELS)
while [ ! -e "$WORK/models.ready" ]; do sleep 0.05; done
learn() { "$BIN/memtirl" learn --method memtirl --max-iterations 5 --wait --timeout 60 --lcm-url "$URL" >"$WORK/learn.txt" 2>&1; }

start_daemon daemon1
"$TOOL" publish --url "$URL" --n 300 --first-id 1 --experts "$EXPERTS" --seed 1 >/dev/null
"$TOOL" wait-status --url "$URL" --held 300 --timeout 10 >/dev/null || fail "300 not held"
learn || fail "learning 1 failed"
learn || fail "learning 2 failed"
"$TOOL" publish --url "$URL" --n 300 --first-id 301 --experts "$EXPERTS" --seed 2 >/dev/null
"$TOOL" wait-status --url "$URL" --held 600 --timeout 10 >/dev/null || fail "600 not held"
learn || fail "learning 3 failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model 3 --store-state ok >/dev/null || fail "3 models, store ok"
stop_daemon

# Overwrite 4 bytes at a quarter and at 60 % of the file (two damaged regions).
size=$(stat -c %s "$STORE/store.log")
for off in $((size / 4)) $((size * 6 / 10)); do
  printf '\xde\xad\xbe\xef' | dd of="$STORE/store.log" bs=1 seek="$off" conv=notrunc status=none
done

start_daemon daemon2
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state degraded --min-lost 2 --error-contains DEGRADED \
  >"$WORK/degraded.txt" || fail "no DEGRADED status with the lost records"
cat "$WORK/degraded.txt"
held=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/degraded.txt")
lost=$(sed -E 's/.* lost=([0-9]+).*/\1/' "$WORK/degraded.txt")
# The damage can hit a model record too: every record is held or counted lost.
[ $((held + lost)) -ge 600 ] || fail "held $held + lost $lost < 600 acknowledged"
[ "$held" -ge 596 ] || fail "4-byte damage at two places lost more than 4 demonstrations (held $held)"
ls "$STORE"/store.log.damaged-* >/dev/null || fail "the damaged bytes were not saved aside"
grep -q "store DEGRADED" "$WORK/daemon2.log" || fail "no report on stderr"

# Still accepting, and the next model id is new.
"$TOOL" publish --url "$URL" --n 100 --first-id 601 --experts "$EXPERTS" --seed 3 >/dev/null
"$TOOL" wait-status --url "$URL" --held $((held + 100)) --timeout 10 >/dev/null || fail "not accepting while degraded"
learn || fail "learning while degraded failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model 4 --store-state degraded >/dev/null || fail "model 4"
stop_daemon

# Cut the tail that holds model 4: id 4 must still never come back.
size=$(stat -c %s "$STORE/store.log")
truncate -s $((size - 200)) "$STORE/store.log"
start_daemon daemon3
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state degraded --min-last-model 4 >/dev/null \
  || fail "the id mark did not survive the cut"
learn || fail "learning after the cut failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model 5 >"$WORK/after-cut.txt" || fail "model 5"
stop_daemon

# More damage at random places inside the log (ROUNDS, default 5): every
# round loses only what the damage touched, counts it, and takes new work.
RANDOM=${CORRUPT_SEED:-$$}
total=$((held + 100))
lost_total=$lost
next_id=6
first=10001
for r in $(seq 1 "${ROUNDS:-5}"); do
  size=$(stat -c %s "$STORE/store.log")
  off=$((size / 10 + (RANDOM * 32768 + RANDOM) % (size * 7 / 10)))
  printf '\xde\xad\xbe\xef' | dd of="$STORE/store.log" bs=1 seek="$off" conv=notrunc status=none
  start_daemon "round$r"
  "$TOOL" wait-status --url "$URL" --timeout 5 --store-state degraded --min-lost $((lost_total + 1)) >"$WORK/r.txt" \
    || fail "round $r: damage at $off not reported"
  held_r=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/r.txt")
  lost_r=$(sed -E 's/.* lost=([0-9]+).*/\1/' "$WORK/r.txt")
  # Demonstrations missing are at most the records counted lost this round (some may be models).
  [ $((total - held_r)) -le $((lost_r - lost_total)) ] \
    || fail "round $r: $((total - held_r)) demonstrations gone but $((lost_r - lost_total)) counted lost"
  echo "round $r: 4 bytes at $off of $size: $((lost_r - lost_total)) record(s) lost, held $held_r"
  lost_total=$lost_r
  "$TOOL" publish --url "$URL" --n 20 --first-id "$first" --experts "$EXPERTS" --seed "$r" >/dev/null
  first=$((first + 20))
  "$TOOL" wait-status --url "$URL" --held $((held_r + 20)) --timeout 10 >/dev/null || fail "round $r: not accepting"
  "$BIN/memtirl" learn --method maxent --max-iterations 3 --wait --timeout 60 --lcm-url "$URL" >/dev/null \
    || fail "round $r: learning failed"
  "$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model "$next_id" >/dev/null || fail "round $r: model $next_id"
  next_id=$((next_id + 1))
  total=$((held_r + 20))
  stop_daemon
done

# An operator who has looked at the damage removes the files: the state clears.
rm -f "$STORE"/store.log.damaged-*
start_daemon daemon4
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state ok --held "$total" >/dev/null \
  || fail "state not ok after the damage files were removed, or demonstrations lost"
stop_daemon
sleep 0.3
kill -0 "$WATCH_MODELS" 2>/dev/null || fail "the model watcher stopped before the end"
"$TOOL" check-models --file "$WORK/models" --min-models $((5 + ${ROUNDS:-5})) || fail "check-models: a model id named two models, or fewer models were seen than published"
echo PASS
