#!/usr/bin/env bash
# The figure of docs/learner-daemon.md, "Incremental mode": sorting precision,
# recall and ILE of every model an incremental learner publishes, against the
# number of demonstrations it had seen.
#
# One simulator, memtirl-learner --incremental (an update every 16 new
# demonstrations) and memtirl-executor --mode evaluate --follow, which
# evaluates the newest model after each table. Demonstrations are sampled
# from the experts' policies on the MDP (learner_test_tool publish): 64 of the
# two published behaviours, then 64 more of all three behaviours of
# learner/tests/data/three_behaviours.ini, 16 at a time, each batch sent once
# the evaluation of the model before it is done.
#
# usage: tools/experiment/incremental_figure.sh [BUILD_DIR [OUT_DIR [PORT]]]
# writes OUT_DIR/{models.txt,outcomes.csv,points.dat,incremental.png}
# (defaults: build, out/incremental-figure, 7690). Needs gnuplot.
# PLOT_ONLY=1 redraws from the files of an earlier run in OUT_DIR.
# Exit 0 done, 70 a tool is missing, 79 a process or a step failed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$here/build}"
out="${2:-$here/out/incremental-figure}"
port="${3:-7690}"
bin="$build/bin"
url="udpm://239.255.76.67:${port}?ttl=0"
two="$here/config/experts.ini"
three="$here/learner/tests/data/three_behaviours.ini"
for exe in memtirl-sim memtirl-learner memtirl-executor memtirl-sort-table memtirl-bus-key learner_test_tool; do
  [ -x "$bin/$exe" ] || { echo "incremental_figure: missing $bin/$exe" >&2; exit 70; }
done
command -v gnuplot >/dev/null || { echo "incremental_figure: gnuplot is missing (tools/install-deps.sh)" >&2; exit 70; }

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
start() { local name="$1"; shift; "$@" >"$out/logs/$name.log" 2>&1 & pids+=($!); }
fail() { echo "incremental_figure: $*" >&2; exit 79; }
say() { printf '[figure %s] %s\n' "$(date +%H:%M:%S)" "$*"; }

if [ "${PLOT_ONLY:-0}" != 1 ]; then
rm -rf "$out"
mkdir -p "$out/logs"
"$bin/memtirl-bus-key" "$out/bus.key" >/dev/null
export MEMTIRL_KEY_FILE="$out/bus.key"
start sim "$bin/memtirl-sim" --lcm-url "$url" --speed 0 --seed 1
start learner "$bin/memtirl-learner" --lcm-url "$url" --incremental --incremental-every 16 \
  --experts "$three" --evaluate-labels
start models "$bin/learner_test_tool" watch-models --url "$url" --out "$out/models.txt" --duration 3600 \
  --ready-file "$out/models.ready"
start table "$bin/memtirl-sort-table" --lcm-url "$url" --csv "$out/outcomes.csv" --label incremental
"$bin/learner_test_tool" wait-status --url "$url" --timeout 20 >/dev/null || fail "no learner status"
while [ ! -e "$out/models.ready" ]; do sleep 0.05; done
start executor "$bin/memtirl-executor" --lcm-url "$url" --mode evaluate --follow --batches 2 --seed 1 \
  --model-timeout 600 --startup-timeout 60

# evaluated N: SORT_OUTCOME rows of the model that has seen N demonstrations.
evaluated() {
  local id
  id=$(awk -v n="$1" '$4 == 0 && $5 == n { print $1 }' "$out/models.txt" | tail -1)
  [ -n "$id" ] && awk -F, -v id="$id" 'NR > 1 && $14 == id' "$out/outcomes.csv" | grep -q .
}
wait_evaluated() {  # N, timeout s
  local t=0
  until evaluated "$1"; do
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null || fail "a process died (logs in $out/logs)"; done
    sleep 0.5; t=$((t + 1))
    [ $t -lt $(($2 * 2)) ] || fail "the model of $1 demonstrations was not evaluated within $2 s"
  done
}

say "64 demonstrations of the two published behaviours"
"$bin/learner_test_tool" publish --url "$url" --n 64 --labels --experts "$two" --seed 5 --first-id 1 \
  --rate 200 >/dev/null
wait_evaluated 64 600
for k in 1 2 3 4; do
  say "16 more, of all three behaviours (batch $k)"
  "$bin/learner_test_tool" publish --url "$url" --n 16 --labels --experts "$three" --seed $((20 + k)) \
    --first-id $((65 + 16 * (k - 1))) >/dev/null
  wait_evaluated $((64 + 16 * k)) 600
done
fi # PLOT_ONLY=1: only the points and the plot, from an earlier run's files

# One point per evaluated model: demonstrations seen, behaviours, ILE %, and
# precision and recall of its behaviours from their summed counts.
awk 'NR == FNR { if ($4 == 0) { demos[$1] = $5; nb[$1] = $6; ile[$1] = $8 } next }
     FNR > 1 { id = $14; tp[id] += $6; fp[id] += $7; fn[id] += $8; seen[id] = 1 }
     END { for (id in seen) if (id in demos) {
             p = 0; r = 0
             if (tp[id] + fp[id] > 0) p = 100 * tp[id] / (tp[id] + fp[id])
             if (tp[id] + fn[id] > 0) r = 100 * tp[id] / (tp[id] + fn[id])
             printf "%d %d %.4f %.2f %.2f %d\n", demos[id], nb[id], ile[id], p, r, id } }' \
  "$out/models.txt" FS=, "$out/outcomes.csv" | sort -n >"$out/points.dat"
say "points (demos behaviours ile% precision% recall% model):"
cat "$out/points.dat"
gnuplot <<GP
set terminal pngcairo size 900,520 font ",11"
set output "$out/incremental.png"
set title "Incremental ME-MTIRL: each model evaluated as published (labels: behaviours; 3rd behaviour from 65 on)"
set xlabel "demonstrations seen by the model"
set ylabel "sorting precision / recall (%)"
set y2label "ILE (% of |V*|)"
set yrange [0:105]
set y2range [0:1<*]
set ytics nomirror
set y2tics
set key bottom right
set grid
set arrow from 64.5, graph 0 to 64.5, graph 1 nohead dt 2
plot "$out/points.dat" using 1:4 with linespoints pt 7 title "precision (all behaviours)", \
     "" using 1:5 with linespoints pt 5 title "recall (all behaviours)", \
     "" using 1:3 axes x1y2 with linespoints pt 9 title "ILE % (right axis)", \
     "" using 1:4:(sprintf("%d", \$2)) with labels offset 0,1 notitle
GP
say "wrote $out/incremental.png"
