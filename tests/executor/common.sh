# Shared by the executor's integration tests that use the real simulator.
# Arguments of every such test: EXECUTOR PROBE SIM SOLVE EXPERTS_INI WORKDIR
EXE=$1 PROBE=$2 SIM=$3 SOLVE=$4 EXPERTS=$5 WORK=$6
mkdir -p "$WORK"
PIDS=()
cleanup() { for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$WORK"/"$TEST".*.log; do [ -f "$f" ] && { echo "--- $f (last 40 lines)"; tail -n 40 "$f"; }; done
  exit 1
}
# The experts' optimal policy tables, computed by the learner library.
make_expert_model() {
  MODEL=$WORK/$TEST.experts.model
  "$SOLVE" --experts "$EXPERTS" --model-out "$MODEL" >"$WORK/$TEST.solve.log" 2>&1 ||
    fail "memtirl-solve failed"
}
# start_sim NAME [options]: the real simulator, output to a log, waited for by
# its first SIM_STATUS rather than by sleeping.
start_sim() {
  local name=$1; shift
  "$SIM" --speed 0 "$@" >"$WORK/$TEST.$name.log" 2>&1 </dev/null &
  SIM_PID=$!
  PIDS+=($SIM_PID)
  "$PROBE" wait SIM_STATUS 30 || fail "memtirl-sim sent no SIM_STATUS"
}
