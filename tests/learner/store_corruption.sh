#!/usr/bin/env bash
# Damage in the middle of the store.
# 1. With the mirror (store.log.mirror, a second copy of every record):
#    MIRROR_ROUNDS (default 20) rounds of one random region (4 to 4,096
#    random bytes at a random place in the middle) overwritten in the log, or
#    in every fourth round in the mirror; each restart must hold every
#    acknowledged demonstration, report the store ok with 0 lost, take new
#    work and hand out a new model id.
# 2. The same bytes damaged in both copies (two faults): the restart reads
#    every record around the damage, reports DEGRADED with the count of lost
#    records (held + lost = everything acknowledged), saves the damaged bytes
#    aside, keeps accepting, and never hands out a model id again, also after
#    the tail with the newest model is cut off from both; then ROUNDS
#    (default 3) more rounds of such damage at random places.
# CORRUPT_SEED repeats the random places.
source "$(dirname "$0")/common.sh"

# Until the end (cleanup stops it): on a loaded machine no fixed duration is safe.
"$TOOL" watch-models --url "$URL" --out "$WORK/models" --duration 86400 --ready-file "$WORK/models.ready" &
WATCH_MODELS=$!
BG_PIDS+=($WATCH_MODELS)
while [ ! -e "$WORK/models.ready" ]; do sleep 0.05; done
learn() { "$BIN/memtirl" learn --method memtirl --max-iterations 5 --wait --timeout 60 --lcm-url "$URL" >"$WORK/learn.txt" 2>&1; }

start_daemon daemon1 --status-hz 20
"$TOOL" publish --url "$URL" --n 300 --first-id 1 --experts "$EXPERTS" --seed 1 >/dev/null
"$TOOL" wait-status --url "$URL" --held 300 --timeout 10 >/dev/null || fail "300 not held"
learn || fail "learning 1 failed"
learn || fail "learning 2 failed"
"$TOOL" publish --url "$URL" --n 300 --first-id 301 --experts "$EXPERTS" --seed 2 >/dev/null
"$TOOL" wait-status --url "$URL" --held 600 --timeout 10 >/dev/null || fail "600 not held"
learn || fail "learning 3 failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model 3 --store-state ok >/dev/null || fail "3 models, store ok"
stop_daemon

cmp -s "$STORE/store.log" "$STORE/store.log.mirror" || fail "the mirror is not a copy of the log"

# 1. One damaged region per restart, repaired from the other copy.
RANDOM=${CORRUPT_SEED:-$$}
echo "CORRUPT_SEED=${CORRUPT_SEED:-$$}"
total=600
next_id=4
first=20001
lost_ack=0
for r in $(seq 1 "${MIRROR_ROUNDS:-20}"); do
  file="$STORE/store.log"
  [ $((r % 4)) -eq 0 ] && file="$STORE/store.log.mirror"
  size=$(stat -c %s "$file")
  len=$((4 + (RANDOM * 32768 + RANDOM) % 4093))
  off=$((size / 10 + (RANDOM * 32768 + RANDOM) % (size * 7 / 10)))
  head -c "$len" /dev/urandom | dd of="$file" bs=1 seek="$off" conv=notrunc status=none
  start_daemon "mirror$r" --status-hz 20
  "$TOOL" wait-status --url "$URL" --timeout 5 >"$WORK/r.txt" || fail "mirror round $r: no status"
  held_r=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/r.txt")
  lost_r=$(sed -E 's/.* lost=([0-9]+).*/\1/' "$WORK/r.txt")
  lost_ack=$((lost_ack + total - held_r))
  echo "mirror round $r: $len bytes at $off of $(basename "$file") ($size B): held $held_r of $total, lost=$lost_r"
  [ "$held_r" -eq "$total" ] || fail "mirror round $r: $((total - held_r)) acknowledged demonstrations lost"
  [ "$lost_r" -eq 0 ] || fail "mirror round $r: $lost_r records counted lost"
  grep -q "store_state=0 " "$WORK/r.txt" || fail "mirror round $r: store not ok"
  if [ "$file" = "$STORE/store.log" ]; then
    grep -q "restored from its mirror" "$WORK/mirror$r.log" || fail "mirror round $r: no report of the repair"
  fi
  "$TOOL" publish --url "$URL" --n 20 --first-id "$first" --experts "$EXPERTS" --seed "$((100 + r))" >/dev/null
  first=$((first + 20))
  total=$((total + 20))
  "$TOOL" wait-status --url "$URL" --held "$total" --timeout 10 >/dev/null || fail "mirror round $r: not accepting"
  if [ $((r % 5)) -eq 0 ]; then
    "$BIN/memtirl" learn --method maxent --max-iterations 3 --wait --timeout 60 --lcm-url "$URL" >/dev/null \
      || fail "mirror round $r: learning failed"
    "$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model "$next_id" >/dev/null \
      || fail "mirror round $r: model $next_id"
    next_id=$((next_id + 1))
  fi
  stop_daemon
  cmp -s "$STORE/store.log" "$STORE/store.log.mirror" || fail "mirror round $r: the copies differ after the restart"
done
echo "mirror: ${MIRROR_ROUNDS:-20} damaged regions, $lost_ack acknowledged demonstrations lost"
[ "$lost_ack" -eq 0 ] || fail "$lost_ack acknowledged demonstrations lost"
models_before=$((next_id - 1))

# 2. Two faults: 4 bytes overwritten at a quarter and at 60 % of both copies.
size=$(stat -c %s "$STORE/store.log")
for off in $((size / 4)) $((size * 6 / 10)); do
  for f in store.log store.log.mirror; do
    printf '\xde\xad\xbe\xef' | dd of="$STORE/$f" bs=1 seek="$off" conv=notrunc status=none
  done
done
acked=$total

start_daemon daemon2 --status-hz 20
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state degraded --min-lost 2 --error-contains DEGRADED \
  >"$WORK/degraded.txt" || fail "no DEGRADED status with the lost records"
cat "$WORK/degraded.txt"
held=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/degraded.txt")
lost=$(sed -E 's/.* lost=([0-9]+).*/\1/' "$WORK/degraded.txt")
# The damage can hit a model record too: every record is held or counted lost.
[ $((held + lost)) -ge "$acked" ] || fail "held $held + lost $lost < $acked acknowledged"
[ "$held" -ge $((acked - 4)) ] || fail "4-byte damage at two places lost more than 4 demonstrations (held $held)"
ls "$STORE"/store.log.damaged-* >/dev/null || fail "the damaged bytes were not saved aside"
grep -q "store DEGRADED" "$WORK/daemon2.log" || fail "no report on stderr"

# Still accepting, and the next model id is new.
"$TOOL" publish --url "$URL" --n 100 --first-id 601 --experts "$EXPERTS" --seed 3 >/dev/null
"$TOOL" wait-status --url "$URL" --held $((held + 100)) --timeout 10 >/dev/null || fail "not accepting while degraded"
m=$((models_before + 1))
learn || fail "learning while degraded failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model "$m" --store-state degraded >/dev/null || fail "model $m"
stop_daemon

# Cut the tail that holds model m from both copies: id m must still never come back.
size=$(stat -c %s "$STORE/store.log")
truncate -s $((size - 200)) "$STORE/store.log"
truncate -s $((size - 200)) "$STORE/store.log.mirror"
start_daemon daemon3 --status-hz 20
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state degraded --min-last-model "$m" >/dev/null \
  || fail "the id mark did not survive the cut"
learn || fail "learning after the cut failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model $((m + 1)) >"$WORK/after-cut.txt" || fail "model $((m + 1))"
stop_daemon

# More damage to both copies at random places (ROUNDS, default 3): every
# round loses only what the damage touched, counts it, and takes new work.
total=$((held + 100))
lost_total=$lost
next_id=$((m + 2))
first=10001
for r in $(seq 1 "${ROUNDS:-3}"); do
  size=$(stat -c %s "$STORE/store.log")
  off=$((size / 10 + (RANDOM * 32768 + RANDOM) % (size * 7 / 10)))
  for f in store.log store.log.mirror; do
    printf '\xde\xad\xbe\xef' | dd of="$STORE/$f" bs=1 seek="$off" conv=notrunc status=none
  done
  start_daemon "round$r" --status-hz 20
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
start_daemon daemon4 --status-hz 20
"$TOOL" wait-status --url "$URL" --timeout 5 --store-state ok --held "$total" >/dev/null \
  || fail "state not ok after the damage files were removed, or demonstrations lost"
stop_daemon
sleep 0.3
kill -0 "$WATCH_MODELS" 2>/dev/null || fail "the model watcher stopped before the end"
"$TOOL" check-models --file "$WORK/models" --min-models $((m + 1 + ${ROUNDS:-3})) || fail "check-models: a model id named two models, or fewer models were seen than published"
echo PASS
