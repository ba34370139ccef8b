#!/usr/bin/env bash
# Lockstep makes the main job machine-independent: two runs with the same
# options, the second with a CPU hog on every core beside it, must give the
# same table1.csv, the same learner store (every demonstration and model) and
# the same learned weights, to the bit.
#   lockstep_determinism.sh SOURCE_DIR BUILD_DIR PORT
set -euo pipefail
src="$1"; build="$2"; port="$3"
tmp=$(mktemp -d)
hogs=()
cleanup() {
  local p
  for p in "${hogs[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

run() {  # name
  local t0=$SECONDS
  bash "$src/tools/launch.sh" --no-build --build "$build" --out "$tmp/$1" --port "$port" \
    --episodes 8 --seeds 1 --batches 1 >"$tmp/$1.out" 2>&1 || { cat "$tmp/$1.out"; fail "run $1 failed"; }
  echo "run $1: $(( SECONDS - t0 )) s"
  "$build/bin/memtirl-run-digest" --store "$tmp/$1/store/store.log" >"$tmp/$1.store"
  "$build/bin/memtirl-run-digest" --model "$tmp/$1/learned-memtirl.model" >"$tmp/$1.model"
}

run quiet
for _ in $(seq 1 "$(nproc)"); do
  ( while :; do :; done ) &
  hogs+=($!)
done
run loaded
for p in "${hogs[@]}"; do kill "$p" 2>/dev/null || true; done

diff "$tmp/quiet/table1.csv" "$tmp/loaded/table1.csv" || fail "table1.csv differs"
diff "$tmp/quiet.store" "$tmp/loaded.store" >/dev/null || {
  diff "$tmp/quiet.store" "$tmp/loaded.store" | head -10; fail "the stores differ"; }
diff "$tmp/quiet.model" "$tmp/loaded.model" >/dev/null || fail "the learned models differ"
demos=$(grep -c '^demo ' "$tmp/quiet.store")
[ "$demos" -eq 8 ] || fail "expected 8 demonstrations in the store, found $demos"
grep -q '^model ' "$tmp/quiet.store" || fail "no model in the store"
cat "$tmp/quiet/table1.csv"
echo "OK: same table, $demos identical demonstrations and an identical model with and without a CPU hog"
