#!/usr/bin/env bash
# memtirl-learner --mdp FILE: the daemon learns on a problem file instead of
# the onion MDP. Demonstrations are checked against that MDP (an onion one and
# one through an impossible transition are refused), the model covers the
# file's states, the ILE uses the file's behaviours, the store reopens against
# the same MDP, and bad --mdp inputs exit with the documented codes.
source "$(dirname "$0")/common.sh"

P="$WORK/gw"
"$BIN/memtirl-problem" gridworld --size 4 --block 2 --experts 2 --slip 0.1 --horizon 12 --seed 3 --out "$P" >/dev/null
"$BIN/memtirl-experiment" --mdp "$P.mdp.json" --experts "$P.experts.ini" --methods maxent --n 12 --seeds 1 \
  --no-plot --save-demos "$WORK/demos" --out "$WORK/exp" >/dev/null 2>&1 || fail "could not sample demonstrations"
D="$WORK/demos/demos_n12_seed1.json"

start_daemon daemon --mdp "$P.mdp.json" --experts "$P.experts.ini" --evaluate-labels
grep -q "MDP from $P.mdp.json: 16 states, 4 actions, 4 features" "$WORK/daemon.log" \
  || fail "the daemon does not say which MDP it learns on"
"$TOOL" publish-file --url "$URL" --demos "$D" --mdp-states 16 --labels >/dev/null
"$TOOL" wait-status --url "$URL" --held 12 --timeout 10 >/dev/null || fail "the 12 gridworld demonstrations were not held"

# Onion demonstrations do not fit this MDP (126 states): refused as range.
"$TOOL" publish --url "$URL" --n 3 --first-id 100 --experts "$EXPERTS" >/dev/null
"$TOOL" wait-status --url "$URL" --held 12 --min-rejected-range 3 --timeout 10 >/dev/null \
  || fail "onion demonstrations were not refused"
# 0 -> 15 is no move of the 4 x 4 grid: refused as inadmissible, naming the step.
cat >"$WORK/bad.json" <<'EOF'
{"format": "memtirl-trajectories", "version": 1,
 "trajectories": [{"id": 1, "label": 0, "states": [0, 1, 15], "actions": [3, 1]}]}
EOF
"$TOOL" publish-file --url "$URL" --demos "$WORK/bad.json" --mdp-states 16 --first-id 200 >/dev/null
"$TOOL" wait-status --url "$URL" --held 12 --min-rejected-inadmissible 1 --error-contains "step 2" --timeout 10 \
  >/dev/null || fail "an impossible transition was not refused with its step"

"$TOOL" wait-model --url "$URL" --timeout 120 --demos 12 --ok --ile --states 16 \
  --ready-file "$WORK/ready" >"$WORK/model.txt" &
CHECK=$!
BG_PIDS+=($CHECK)
while [ ! -e "$WORK/ready" ]; do sleep 0.05; done
"$BIN/memtirl" learn --method memtirl --seed 1 --lcm-url "$URL" >/dev/null || fail "memtirl learn failed"
wait $CHECK || fail "the model did not pass the check: $(cat "$WORK/model.txt")"
cat "$WORK/model.txt"
stop_daemon

# The store reopens against the same MDP: nothing is damaged.
start_daemon daemon2 --mdp "$P.mdp.json"
"$TOOL" wait-status --url "$URL" --held 12 --store-state ok --timeout 10 >/dev/null \
  || fail "the stored gridworld demonstrations did not come back"
stop_daemon

# Bad --mdp inputs: exit codes of README.md "Exit codes", a message naming the file.
expect() { # CODE PATTERN ARGS...
  local code="$1" pat="$2" rc=0; shift 2
  timeout 20 "$BIN/memtirl-learner" --lcm-url "$URL" --store "$WORK/other" "$@" >"$WORK/bad.log" 2>&1 || rc=$?
  [ "$rc" -eq "$code" ] || fail "memtirl-learner $*: expected exit $code, got $rc: $(cat "$WORK/bad.log")"
  grep -q -- "$pat" "$WORK/bad.log" || fail "memtirl-learner $*: no '$pat' in: $(cat "$WORK/bad.log")"
}
expect 66 "$WORK/none.json" --mdp "$WORK/none.json"
echo '{"format": "memtirl-mdp", "version": 1, "num_states": 2,' >"$WORK/broken.json"
expect 65 "broken.json" --mdp "$WORK/broken.json"
expect 64 "own start" --mdp "$P.mdp.json" --start uniform
expect 78 "expected 4\|4 features\|has 8" --mdp "$P.mdp.json" --experts "$EXPERTS"
"$BIN/memtirl-problem" garnet --states 5000 --branching 1 --out "$WORK/big" >/dev/null
expect 78 "at most 4096 states" --mdp "$WORK/big.mdp.json"
echo PASS
