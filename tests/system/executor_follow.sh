#!/usr/bin/env bash
# memtirl-executor --mode evaluate --follow against the real learner and
# simulator (docs/executor.md, "Following the learner"): the executor
# evaluates the learner's first model, waits, and when the learner publishes
# a second one evaluates that one too; every SORT_OUTCOME names the model it
# evaluated, and --follow 2 ends the executor (exit 0) after the second table.
# The learner re-publishes its last model every second (--republish 1, which
# also covers an executor that subscribed after the first publication): a
# model heard again must not be evaluated again.
#   executor_follow.sh SOURCE_DIR BUILD_DIR PORT
set -euo pipefail
src="$1"; build="$2"; port="$3"
bin="$build/bin"
url="udpm://239.255.76.67:${port}?ttl=0"
experts="$src/config/experts.ini"
work="$(mktemp -d "${TMPDIR:-/tmp}/memtirl-follow.XXXXXX")"
pids=()
learner_pid=""
exec_pid=""
cleanup() {
  local rc=$?
  for p in "${pids[@]}" $learner_pid $exec_pid; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}" $learner_pid $exec_pid; do wait "$p" 2>/dev/null || true; done
  if [ $rc -ne 0 ]; then
    for f in "$work"/*.log "$work"/outcomes.csv; do [ -e "$f" ] && { echo "--- $f ---"; tail -40 "$f"; }; done
  fi
  rm -rf "$work"
  exit $rc
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
for exe in memtirl-sim memtirl-learner memtirl-executor memtirl-sort-table memtirl learner_test_tool; do
  [ -x "$bin/$exe" ] || fail "missing $bin/$exe"
done

start_learner() {
  "$bin/memtirl-learner" --lcm-url "$url" --store "$work/store" --republish 1 >>"$work/learner.log" 2>&1 &
  learner_pid=$!
  "$bin/learner_test_tool" wait-status --url "$url" --timeout 20 >/dev/null || fail "no learner status"
}
# learn N: one ME-MTIRL request answered; prints the new model's id.
learn() {
  "$bin/memtirl" learn --method memtirl --wait --timeout 120 --lcm-url "$url" >"$work/learn$1.txt" 2>&1 ||
    fail "learn $1 failed: $(cat "$work/learn$1.txt")"
  sed -n 's/^model \([0-9]*\) .*/\1/p' "$work/learn$1.txt" | head -1
}
# outcomes ID: SORT_OUTCOME rows that name model ID.
outcomes() { awk -F, -v id="$1" 'NR > 1 && $14 == id' "$work/outcomes.csv" 2>/dev/null | wc -l; }
# wait_rows ID N SECONDS
wait_rows() {
  local t=0
  until [ "$(outcomes "$1")" -ge "$2" ]; do
    # The executor may end right after its last SORT_OUTCOME, before
    # memtirl-sort-table has written it: dead only counts after a grace.
    if ! kill -0 "$exec_pid" 2>/dev/null; then
      sleep 2
      [ "$(outcomes "$1")" -ge "$2" ] && break
      fail "the executor exited before evaluating model $1"
    fi
    sleep 0.2; t=$((t + 1))
    [ $t -lt $(($3 * 5)) ] || fail "model $1 was not evaluated within $3 s ($(outcomes "$1") rows)"
  done
}

"$bin/memtirl-sim" --lcm-url "$url" --speed 0 --seed 1 >"$work/sim.log" 2>&1 &
pids+=($!)
start_learner
"$bin/memtirl-sort-table" --lcm-url "$url" --csv "$work/outcomes.csv" --label follow >"$work/table.log" 2>&1 &
pids+=($!)
"$bin/memtirl-executor" --lcm-url "$url" --mode evaluate --follow 2 --batches 1 --seed 1 \
  --model-timeout 120 --startup-timeout 30 >"$work/executor.log" 2>&1 &
exec_pid=$!

"$bin/learner_test_tool" publish --url "$url" --n 24 --labels --experts "$experts" --seed 5 --first-id 1 >/dev/null
first=$(learn 1)
[ -n "$first" ] || fail "no model id in: $(cat "$work/learn1.txt")"
grep -q "2 behaviours" "$work/learn1.txt" || fail "the first model does not have 2 behaviours: $(cat "$work/learn1.txt")"
wait_rows "$first" 2 40
echo "model $first evaluated: $(outcomes "$first") outcomes"
"$bin/learner_test_tool" wait-status --url "$url" --timeout 5 >/dev/null || fail "learner status lost"

# While the executor waits it hears the first model again every second
# (--republish 1), then the second model.
"$bin/learner_test_tool" publish --url "$url" --n 16 --labels --experts "$experts" --seed 6 --first-id 100 >/dev/null
"$bin/learner_test_tool" wait-status --url "$url" --held 40 --timeout 10 >/dev/null || fail "the 16 were not held"
second=$(learn 2)
[ -n "$second" ] && [ "$second" -gt "$first" ] || fail "the second model id '$second' is not above $first"
wait_rows "$second" 2 40
rc=0
timeout 30 tail --pid="$exec_pid" -f /dev/null || fail "the executor did not end after its second table"
wait "$exec_pid" || rc=$?
exec_pid=""
[ $rc -eq 0 ] || fail "the executor exited with $rc after --follow 2"
[ "$(outcomes "$first")" -eq 2 ] || fail "model $first was evaluated more than once ($(outcomes "$first") rows)"
rows=$(awk 'NR > 1' "$work/outcomes.csv" | wc -l)
[ "$rows" -eq 4 ] || fail "expected 4 outcomes (2 behaviours x 2 models), got $rows"
echo "PASS: the executor evaluated model $first, then followed the learner to model $second"
