#!/usr/bin/env bash
# The whole pipeline with short settings, through tools/launch.sh: expert
# demonstrations recorded from the simulator, learned by the daemon,
# executed by the executor; checks the table and the learned model.
#   pipeline.sh SOURCE_DIR BUILD_DIR RUN_DIR PORT
set -euo pipefail
src="$1"; build="$2"; run="$3"; port="$4"
rm -rf "$run"
bash "$src/tools/launch.sh" --no-build --build "$build" --out "$run" --port "$port" \
  --episodes 32 --batches 1 --log-world
fail() { echo "FAIL: $*" >&2; exit 1; }
[ -s "$run/table1.csv" ] || fail "no table1.csv"
[ -s "$run/table1.md" ] || fail "no table1.md"
experts=$(grep -c '^Expert,' "$run/table1.csv")
[ "$experts" -eq 2 ] || fail "expected 2 expert rows, got $experts"
learned=$(grep -c '^memtirl,' "$run/table1.csv")
[ "$learned" -ge 1 ] || fail "no learned rows"
grep -q "OK, 2 behaviours" "$run/logs/learn-memtirl.log" || {
  head -5 "$run/logs/learn-memtirl.log"; fail "the model does not have 2 behaviours"; }
# Every row accounts for all onions of its batch (8): TP+FP+FN+TN.
awk -F, 'NR > 1 { d = $5 + $6 + $7 + $8 - 8; if (d * d > 1e-6) { bad = 1; print "bad row: " $0 } } END { exit bad }' \
  "$run/table1.csv" || fail "a row does not account for 8 onions"
echo "OK: pipeline produced the table with $learned learned behaviour rows"
