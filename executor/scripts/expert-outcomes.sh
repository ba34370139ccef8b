#!/bin/bash
# Measures the experts' sorting outcomes through memtirl-executor: for each
# seed, the executor resets the real simulator with that seed and runs each
# expert behaviour for 3 batches of 8 onions; prints every row and then the
# mean and standard deviation of TP, FP, FN, TN, precision and recall.
# usage: expert-outcomes.sh BIN_DIR [SEEDS=10] [PORT=7641]
set -eu
BIN=$1 SEEDS=${2:-10} PORT=${3:-7641}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
export LCM_DEFAULT_URL="udpm://239.255.76.67:$PORT?ttl=0"
TMP=$(mktemp -d)
# A bus key for this run unless one is given (docs/security.md).
if [ -z "${MEMTIRL_KEY_FILE:-}" ]; then
  "$BIN/memtirl-bus-key" "$TMP"/bus.key
  export MEMTIRL_KEY_FILE="$TMP"/bus.key
fi
trap 'kill $SIM 2>/dev/null; wait 2>/dev/null; rm -rf "$TMP"' EXIT
"$BIN/memtirl-solve" --experts "$ROOT/config/experts.ini" --model-out "$TMP/experts.model" >/dev/null 2>&1
"$BIN/memtirl-sim" --lockstep >"$TMP/sim.log" 2>&1 </dev/null &
SIM=$!
for s in $(seq 1 "$SEEDS"); do
  "$BIN/memtirl-executor" --mode evaluate --model "$TMP/experts.model" --seed "$s" \
      --startup-timeout 30 2>>"$TMP/executor.log" | grep -v '^#' | grep -v '^behaviour' |
      sed "s/^/seed $s /"
done | tee "$TMP/rows"
awk '
  { n[$3]++; for (k = 4; k <= 9; ++k) { v = ($k == "-") ? 0 : $k; s[$3, k] += v; q[$3, k] += v * v } }
  END {
    split("TP FP FN TN P% R%", name, " ")
    for (b in n) {
      printf "%-20s over %d seeds:", b, n[b]
      for (k = 4; k <= 9; ++k) {
        m = s[b, k] / n[b]; sd = sqrt(q[b, k] / n[b] - m * m)
        printf "  %s %.1f±%.1f", name[k - 3], m, sd
      }
      printf "\n"
    }
  }' "$TMP/rows"
