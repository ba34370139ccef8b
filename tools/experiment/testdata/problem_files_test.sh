#!/bin/sh
# End-to-end checks of learning on problem files (issue 11): memtirl-experiment
# with --mdp/--expert/--demos/--instances/--random-experts, memtirl learn-files,
# and the errors (with file, line and exit code) for bad input.
#   problem_files_test.sh EXPERIMENT SOLVE MEMTIRL TESTDATA_DIR ONION_EXPERTS
set -eu
EXP=$1 SOLVE=$2 CLI=$3 DATA=$4 ONION_EXPERTS=$5
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_exit CODE PATTERN cmd...: the command exits with CODE and stderr matches PATTERN.
expect_exit() {
    code=$1 pat=$2; shift 2
    set +e; "$@" >"$d/out" 2>"$d/err"; rc=$?; set -e
    [ "$rc" -eq "$code" ] || { cat "$d/err" >&2; fail "exit $rc, expected $code: $*"; }
    grep -q -- "$pat" "$d/err" || { cat "$d/err" >&2; fail "stderr lacks '$pat': $*"; }
}
MDP=$DATA/chain.json EXPERTS=$DATA/chain_experts.ini DEMOS=$DATA/chain_demos.json

# 1. Sampling on a problem file (discount 1, 3 features) with noisy experts.
"$EXP" --mdp "$MDP" --experts "$EXPERTS" --expert 0=eps:0.1,go-right=boltzmann:5 --methods memtirl,maxent \
    --n 4,8 --seeds 2 --out "$d/a" --no-plot >/dev/null 2>&1 || fail "experiment --mdp"
head -1 "$d/a/ile.csv" | grep -qx 'method,n_demos,seed,ile,ile_pct,clusters,ari,seconds' || fail "ile.csv header"
head -1 "$d/a/ile_detail.csv" | grep -q ',evd,matched_ile,matched_ile_pct,matched_evd,nmi,fscore,behaviours,cpu_seconds,error$' \
    || fail "ile_detail.csv header"
[ "$(wc -l < "$d/a/ile.csv")" -eq 9 ] || fail "ile.csv rows"
grep -q 'nan' "$d/a/ile.csv" && fail "a run failed"
# 2. Given demonstrations: one size, N = the file's 6, memtirl separates them.
"$EXP" --mdp "$MDP" --experts "$EXPERTS" --demos "$DEMOS" --seeds 1 --out "$d/b" --no-plot >/dev/null 2>&1 \
    || fail "experiment --demos"
[ "$(sed -n 2p "$d/b/ile.csv" | cut -d, -f2,6,7)" = "6,2,1" ] || fail "demos run: $(sed -n 2p "$d/b/ile.csv")"
# Saved demonstrations replay exactly: the same scores with --demos.
"$EXP" --mdp "$MDP" --experts "$EXPERTS" --expert eps:0.2 --n 8 --seeds 2 --save-demos "$d/saved" --out "$d/s1" \
    --no-plot >/dev/null 2>&1 || fail "save-demos"
"$EXP" --mdp "$MDP" --experts "$EXPERTS" --demos "$d/saved/demos_n8_seed2.json" --seeds 2 --out "$d/s2" \
    --no-plot >/dev/null 2>&1 || fail "replay"
[ "$(sed -n 3p "$d/s1/ile.csv" | cut -d, -f1-7)" = "$(sed -n 3p "$d/s2/ile.csv" | cut -d, -f1-7)" ] \
    || fail "replayed demonstrations score differently"
# 3. Fresh true rewards per seed, drawn or listed.
"$EXP" --mdp "$MDP" --random-experts 2:2 --n 6 --seeds 2 --out "$d/c" --no-plot >/dev/null 2>&1 || fail "random experts"
printf '# two instances\n%s\n\n%s\n' "$EXPERTS" "$EXPERTS" > "$d/instances.txt"
"$EXP" --mdp "$MDP" --instances "$d/instances.txt" --n 6 --seeds 2 --out "$d/e" --no-plot >/dev/null 2>&1 \
    || fail "instances"

# The onion MDP exported to a file gives the built-in onion's results exactly.
"$SOLVE" --export-mdp "$d/onion.json" >/dev/null
"$EXP" --mdp "$d/onion.json" --experts "$ONION_EXPERTS" --methods maxent,memtirl --n 4 --seeds 1 --steps 20 \
    --out "$d/f1" --no-plot >/dev/null 2>&1 || fail "onion as a file"
"$EXP" --experts "$ONION_EXPERTS" --methods maxent,memtirl --n 4 --seeds 1 --steps 20 --out "$d/f2" --no-plot \
    >/dev/null 2>&1 || fail "onion built in"
[ "$(cut -d, -f1-7 "$d/f1/ile.csv")" = "$(cut -d, -f1-7 "$d/f2/ile.csv")" ] || fail "exported onion differs"

# 4. Bad input: the exit code of README.md's table, with file and line.
expect_exit 78 'experts.ini:[0-9]*: weights has 8 values, expected 3' "$EXP" --mdp "$MDP" --experts "$ONION_EXPERTS" --out "$d/x"
expect_exit 64 "unknown expert model 'gauss:3'" "$EXP" --expert gauss:3 --out "$d/x"
expect_exit 64 "no behaviour 'sideways'" "$EXP" --mdp "$MDP" --experts "$EXPERTS" --expert sideways=hard --out "$d/x"
sed 's/"p": 0.9/"p": 0.8/' "$MDP" > "$d/badp.json"
expect_exit 65 'badp.json:[0-9]*: outcome probabilities do not sum to 1' "$EXP" --mdp "$d/badp.json" --experts "$EXPERTS" --out "$d/x"
printf '%s\n' '{"format": "memtirl-trajectories", "version": 1, "trajectories": [' \
    '{"id": 1, "label": 0, "states": [0], "actions": [2]},' \
    '{"id": 2, "label": 1, "states": [0, 0], "actions": [0]}]}' > "$d/inadmissible.json"
expect_exit 65 'inadmissible.json:3: demonstration 2 step 0: action 0 is not admissible in state 0' \
    "$EXP" --demos "$d/inadmissible.json" --out "$d/x"
expect_exit 65 'scoring needs labels' "$EXP" --mdp "$MDP" --experts "$EXPERTS" --demos "$DATA/chain_demos_unlabeled.json" --out "$d/x"

# 5. learn-files: JSON model; the two walkers are separated.
"$CLI" learn-files --mdp "$MDP" --demos "$DEMOS" --method memtirl --out "$d/model.json" 2>/dev/null || fail "learn-files"
grep -q '"format": "memtirl-learned-model"' "$d/model.json" || fail "model format"
grep -q '"demonstrations": \[1, 3, 5\]' "$d/model.json" || fail "model clusters"
grep -q '"demonstrations": \[2, 4, 6\]' "$d/model.json" || fail "model clusters"
[ "$(grep -o '"behaviour": ' "$d/model.json" | wc -l)" -eq 6 ] || fail "model assignments"
grep -q '"policy": \[0, 0, 0, 0, 0\]' "$d/model.json" || fail "go-left policy"
grep -q '"learn_seconds"' "$d/model.json" || fail "timings"
"$CLI" learn-files --mdp "$MDP" --demos "$DATA/chain_demos_unlabeled.json" --method maxent --out - > "$d/m2.json" 2>/dev/null \
    || fail "learn-files maxent"
grep -q '"index": 0' "$d/m2.json" || fail "maxent model"
expect_exit 65 'inadmissible.json:3: demonstration 2 step 0: action 0 is not admissible' \
    "$CLI" learn-files --mdp "$d/onion.json" --demos "$d/inadmissible.json" --method memtirl --out "$d/x.json"
expect_exit 64 "unknown method 'nope'" "$CLI" learn-files --mdp "$MDP" --demos "$DEMOS" --method nope --out "$d/x.json"
expect_exit 64 "unknown parameter 'zeta'" "$CLI" learn-files --mdp "$MDP" --demos "$DEMOS" --method memtirl --param zeta=1 --out "$d/x.json"
[ -e "$d/x.json" ] && fail "an output was written on error"
echo "problem_files_test: all checks passed"
