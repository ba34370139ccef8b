#!/bin/sh
# The evaluation suite of issue 12 (docs/memtirl.md, section 11.10): ME-MTIRL
# with the evidence rule (selection=1, default) and the first lambda rule
# (selection=0) beside EM-MLIRL (K known) and DPM-BIRL, on the same
# demonstrations (memtirl-experiment gives every method of one invocation and
# every invocation with the same --n/--seeds/--expert/--steps the same data).
#
#   learner/bench/selection_suite.sh [OUT]          (default OUT: selection-suite)
#
# Environment (defaults in brackets): BIN [build/bin], SEEDS [10],
# NS [2,4,8,16,32], STEPS ["5 10 50"], EXPERTS ["hard eps:0.1 eps:0.2
# boltzmann:5 boltzmann:20"], THREADS [2], GRID [1] (also the 3-expert GridWorld
# protocol of Choi & Kim: 8x8, slip 0.3, 5 of 16 weights, 2 x 40 steps per
# expert, 10 instances; run first), ONION [1], SUMMARY_ONLY [0] (1: only
# rebuild OUT/summary.md from the runs already in OUT), SHARD [""] (I/N: run
# only slice I of N of every run set, memtirl-experiment --shard, into
# <set>/shard-I/partial.txt, and write no summary; run the N slices anywhere
# into copies of OUT, gather them in one OUT), MERGE [0] (1: merge every
# <set>/shard-*/ into <set>, then write the summary; runs nothing else).
# Writes OUT/<suite>/<label>/ile_detail.csv per run set and OUT/summary.md:
# per cell and method the runs with the right number of clusters, the median
# and mean EVD, the median ARI, the mean F-score and the median matched ILE
# over seeds. Exit codes: 0 done, 1 a run failed (its stderr is in OUT/*.log).
set -eu
OUT=${1:-selection-suite}
BIN=${BIN:-build/bin}
SEEDS=${SEEDS:-10}
NS=${NS:-2,4,8,16,32}
STEPS=${STEPS:-"5 10 50"}
EXPERTS=${EXPERTS:-"hard eps:0.1 eps:0.2 boltzmann:5 boltzmann:20"}
THREADS=${THREADS:-2}
GRID=${GRID:-1}
ONION=${ONION:-1}
SHARD=${SHARD:-}
MERGE=${MERGE:-0}
if [ "$MERGE" = 1 ]; then
    SUMMARY_ONLY=1
fi
mkdir -p "$OUT"

run() { # dir, then memtirl-experiment arguments
    d=$1
    shift
    mkdir -p "$d"
    if [ -n "$SHARD" ]; then
        "$BIN/memtirl-experiment" "$@" --seeds "$SEEDS" --threads "$THREADS" --no-plot --shard "$SHARD" \
            --out "$d/shard-${SHARD%/*}" > "$d.shard-${SHARD%/*}.log" 2>&1 \
            || { echo "selection_suite: failed, see $d.shard-${SHARD%/*}.log" >&2; exit 1; }
        return 0
    fi
    "$BIN/memtirl-experiment" "$@" --seeds "$SEEDS" --threads "$THREADS" --no-plot --out "$d" \
        > "$d.log" 2>&1 || { echo "selection_suite: failed, see $d.log" >&2; exit 1; }
}

if [ "${SUMMARY_ONLY:-0}" = 0 ]; then
if [ "$GRID" = 1 ]; then
    "$BIN/memtirl-problem" gridworld --slip 0.3 --out "$OUT/gw" > /dev/null
    c="$OUT/grid/hard-T40"
    g="--mdp $OUT/gw.mdp.json --random-experts 3:5 --steps 40 --n 6"
    # shellcheck disable=SC2086
    run "$c/base" $g --methods memtirl,emmlirl,dpmbirl --param emmlirl:clusters=3
    # shellcheck disable=SC2086
    run "$c/lambda" $g --methods memtirl --param memtirl:selection=0
    # shellcheck disable=SC2086
    run "$c/em2" $g --methods emmlirl --param emmlirl:clusters=2
fi

if [ "$ONION" = 1 ]; then
    for ex in $EXPERTS; do
        for T in $STEPS; do
            c="$OUT/onion/$(echo "$ex" | tr ':' '_')-T$T"
            # Two behaviours: EM-MLIRL's K known is its default K = 2.
            run "$c/base" --expert "$ex" --steps "$T" --n "$NS" --methods memtirl,emmlirl,dpmbirl
            run "$c/lambda" --expert "$ex" --steps "$T" --n "$NS" --methods memtirl \
                --param memtirl:selection=0
        done
    done
fi
fi

if [ -n "$SHARD" ]; then
    echo "selection_suite: shard $SHARD written; gather all shards in $OUT and run MERGE=1 for the summary"
    exit 0
fi
if [ "$MERGE" = 1 ]; then
    for p in "$OUT"/*/*/*/shard-0; do
        [ -d "$p" ] || continue
        d=${p%/shard-0}
        "$BIN/memtirl-experiment" --merge --out "$d" "$d"/shard-* > "$d.merge.log" 2>&1 \
            || { echo "selection_suite: merge failed, see $d.merge.log" >&2; exit 1; }
    done
fi

# One line per (suite, expert, steps, N, method): medians over seeds.
{
    echo "| problem | expert | steps | N | method | right count | EVD median | EVD mean | ARI median | F-score mean | matched ILE median |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|"
    for f in "$OUT"/*/*/*/ile_detail.csv; do
        rel=${f#"$OUT"/}
        prob=${rel%%/*}
        rest=${rel#*/}
        cell=${rest%%/*}
        set=${rest#*/}
        set=${set%%/*}
        awk -F, -v prob="$prob" -v cell="$cell" -v set="$set" '
            NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
            $col["error"] != "" { next }
            {
                m = $col["method"]
                if (set == "lambda") m = "memtirl-lambda"
                else if (m == "memtirl") m = "memtirl-evidence"
                else if (m == "emmlirl") m = (set == "em2") ? "emmlirl-K2" : "emmlirl-Kknown"
                print prob, cell, $col["n_demos"], m, ($col["clusters"] == $col["behaviours"]), $col["evd"], $col["ari"], $col["fscore"], $col["matched_ile"]
            }' "$f"
    done | sort -k1,1 -k2,2 -k3,3n -k4,4 | awk '
        function median(a, n,   i, j, t) {
            for (i = 2; i <= n; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
            return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
        }
        function flush() {
            if (!n) return
            split(key, k, SUBSEP)
            ex = k[2]; sub(/-T[0-9]+$/, "", ex); st = k[2]; sub(/^.*-T/, "", st)
            printf "| %s | %s | %s | %s | %s | %d/%d | %.4g | %.4g | %.3f | %.3f | %.4g |\n", k[1], ex, st, k[3], k[4], good, n, median(evd, n), sevd / n, median(ari, n), sf / n, median(mi, n)
            n = good = sevd = sf = 0; delete evd; delete ari; delete mi
        }
        {
            kk = $1 SUBSEP $2 SUBSEP $3 SUBSEP $4
            if (kk != key) { flush(); key = kk }
            n++; good += $5; evd[n] = $6 + 0; sevd += $6; ari[n] = $7 + 0; sf += $8; mi[n] = $9 + 0
        }
        END { flush() }'
} > "$OUT/summary.md"
echo "selection_suite: wrote $OUT/summary.md"
