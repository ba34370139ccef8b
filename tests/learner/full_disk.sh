#!/usr/bin/env bash
# A full disk: demonstrations that cannot be stored are refused and counted
# (held + refused = sent), stderr gets at most about a line a second, a model
# that cannot be stored is never published (the request is answered with
# STATUS_FAILED and its id is retired), and once there is space again
# everything works and no id comes back after a restart; EPISODES (default 3)
# times. The store is on a small tmpfs in a private mount namespace (needs
# root; skipped otherwise).
if [ -z "${MEMTIRL_IN_MOUNT_NS:-}" ]; then
  if [ "$(id -u)" -ne 0 ] || ! unshare -m --propagation private true 2>/dev/null; then
    echo "SKIP: needs root and unshare -m for a private tmpfs"
    exit 77
  fi
  exec env MEMTIRL_IN_MOUNT_NS=1 unshare -m --propagation private bash "$0" "$@"
fi
source "$(dirname "$0")/common.sh"
DISK="$WORK/disk"
mkdir -p "$DISK"
mount -t tmpfs -o size=2m tmpfs "$DISK" || fail "cannot mount a tmpfs"
# set -e is on: nothing in the trap may fail before cleanup has run.
trap 'rc=$?; set +e; umount -l "$DISK" 2>/dev/null; (exit $rc); cleanup' EXIT
STORE="$DISK/store"

# Until the end (cleanup stops it): on a loaded machine no fixed duration is safe.
"$TOOL" watch-models --url "$URL" --out "$WORK/models" --duration 86400 --ready-file "$WORK/models.ready" &
WATCH_MODELS=$!
BG_PIDS+=($WATCH_MODELS)
while [ ! -e "$WORK/models.ready" ]; do sleep 0.05; done
learn() { "$BIN/memtirl" learn --method memtirl --max-iterations 5 --wait --timeout 60 --lcm-url "$URL" >"$WORK/learn.txt" 2>&1; }

start_daemon daemon1
"$TOOL" publish --url "$URL" --n 64 --first-id 1 --experts "$EXPERTS" --seed 1 >/dev/null
"$TOOL" wait-status --url "$URL" --held 64 --timeout 10 >/dev/null || fail "64 not held"
learn || fail "the first learning failed"

# EPISODES (default 3) times: fill the disk, send, learn, free the space.
held=64
refused_before=0
not_stored=0
last_id=1
first=1001
for e in $(seq 1 "${EPISODES:-3}"); do
  dd if=/dev/zero of="$DISK/filler" bs=4096 status=none 2>/dev/null || true
  full_since=$SECONDS
  lines_before=$(grep -c "refused" "$WORK/daemon1.log" || true)
  "$TOOL" publish --url "$URL" --n 500 --first-id "$first" --rate 1000 --experts "$EXPERTS" --seed "$e" >/dev/null
  first=$((first + 500))
  # Every demonstration sent is held or counted as refused.
  ok=""
  for _ in $(seq 1 40); do
    "$TOOL" wait-status --url "$URL" --timeout 2 >"$WORK/s.txt" || continue
    held_now=$(sed -E 's/.*held=([0-9]+).*/\1/' "$WORK/s.txt")
    refused=$(sed -E 's/.*refused_disk=([0-9]+).*/\1/' "$WORK/s.txt")
    if [ $((held_now + refused)) -eq $((held + refused_before + 500)) ]; then ok=1; break; fi
  done
  cat "$WORK/s.txt"
  [ -n "$ok" ] || fail "episode $e: held $held_now + refused_disk $refused != $((held + refused_before + 500))"
  [ $((refused - refused_before)) -gt 400 ] || fail "episode $e: only $((refused - refused_before)) refused on a full disk"
  "$TOOL" wait-status --url "$URL" --timeout 5 --store-state failing --error-contains "demonstrations not accepted" \
    >/dev/null || fail "episode $e: status does not show the failing store"

  # A model that cannot be stored is not published; the request gets an answer.
  rc=0
  learn || rc=$?
  head -3 "$WORK/learn.txt"
  [ $rc -eq 1 ] || fail "episode $e: learning on a full disk exited $rc, not 1 (failed)"
  grep -q "not stored" "$WORK/learn.txt" || fail "episode $e: the answer does not say the model was not stored"
  not_stored=$((not_stored + 1))
  "$TOOL" wait-status --url "$URL" --timeout 5 --min-not-stored "$not_stored" >/dev/null \
    || fail "episode $e: models_not_stored not counted"
  lines=$(( $(grep -c "refused" "$WORK/daemon1.log" || true) - lines_before ))
  elapsed=$((SECONDS - full_since))
  echo "episode $e: full disk for ${elapsed}s: $((refused - refused_before)) refused, $lines stderr line(s) about it"
  [ "$lines" -le $((elapsed + 2)) ] || fail "episode $e: $lines refusal lines in ${elapsed}s: not rate-limited"

  # Space again: demonstrations and models are stored; the failed run's id stays retired.
  rm -f "$DISK/filler"
  "$TOOL" publish --url "$URL" --n 100 --first-id "$first" --experts "$EXPERTS" --seed $((100 + e)) >/dev/null
  first=$((first + 100))
  held=$((held_now + 100))
  refused_before=$refused
  "$TOOL" wait-status --url "$URL" --timeout 10 --held "$held" --store-state ok >/dev/null \
    || fail "episode $e: not accepting once there is space again"
  learn || fail "episode $e: learning once there is space again failed"
  last_id=$((last_id + 2))
  "$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model "$last_id" >/dev/null || fail "episode $e: model $last_id"
done
stop_daemon
start_daemon daemon2
"$TOOL" wait-status --url "$URL" --timeout 5 --held "$held" --min-last-model "$last_id" >/dev/null \
  || fail "the restart lost demonstrations or ids"
learn || fail "learning after the restart failed"
"$TOOL" wait-status --url "$URL" --timeout 5 --min-last-model $((last_id + 1)) >/dev/null || fail "model $((last_id + 1))"
stop_daemon
sleep 0.3
kill -0 "$WATCH_MODELS" 2>/dev/null || fail "the model watcher stopped before the end"
"$TOOL" check-models --file "$WORK/models" --min-models $((2 + ${EPISODES:-3})) || fail "check-models: a model id named two models, or fewer models were seen than published"
# The retired ids (2, 4, ...: one per episode) were never published.
for e in $(seq 1 "${EPISODES:-3}"); do
  if awk -v id=$((2 * e)) '$1 == id' "$WORK/models" | grep -q .; then fail "model $((2 * e)), never stored, was published"; fi
done
echo PASS
