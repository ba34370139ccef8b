#!/usr/bin/env bash
# memtirl main job: starts the simulator, the learner daemon and lcm-logger,
# waits until each reports ready, runs the scenario and shuts everything down
# cleanly on exit or Ctrl-C (no orphan processes).
#
# Default scenario: the expert demonstrates 64 episodes -> the learner runs
# ME-MTIRL -> the executor evaluates the experts and each learned behaviour on
# seeded batches -> the sorting table is printed and saved (Markdown and CSV).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

method=memtirl
episodes=64
seeds=5
speed=0
keep=0
build="$here/build"
out=""
port=7667
experts="$here/config/experts.ini"
eval_batches=3
skip_build=0
log_world=0
render=0

usage() {
  cat <<USAGE
usage: tools/launch.sh [options]
Runs the memtirl main job end to end (installs missing packages and builds first).

options:
  --method LIST     learning methods, comma-separated, each learning from the same
                    demonstrations: memtirl (default), emmlirl, dpmbirl, maxent
  --episodes N      expert demonstrations to record (default $episodes)
  --seeds K         evaluation seeds: each behaviour runs on K seeded sets of
                    batches and the table averages them (default $seeds, as the
                    paper averaged 5 trials; one seed of 24 onions moves a
                    behaviour's recall by 8 points per onion)
  --batches B       batches of 8 onions per behaviour and seed (default $eval_batches)
  --speed S         simulator speed: 0 = as fast as possible (default), 1 = real time
  --experts FILE    expert behaviours (default config/experts.ini)
  --port P          LCM UDP port; the URL is udpm://239.255.76.67:P?ttl=0 (default $port)
  --out DIR         where logs, the LCM log, the store, the tables and this
                    run's bus key (bus.key, mode 0600) go
                    (default out/run-YYYYmmdd-HHMMSS)
  --build DIR       build folder (default build/)
  --no-build        do not install packages or build; use the existing build folder
  --log-world       also record WORLD_STATE (large: it runs at the simulator's
                    fixed rate, many times real time at speed 0)
  --render          record WORLD_STATE (as --log-world) and, after the run,
                    draw it with memtirl-render: one MP4 per simulator run
                    and the workspace map as PNG in DIR/render (the run
                    itself is not slowed: rendering starts after it)
  --keep            leave the processes running for inspection when done
                    (Ctrl-C then stops them)
  -h, --help        this text

exit codes: 0 success; 64 bad option; 66 --experts cannot be read;
            70 build or dependency failure;
            79 a process failed to start or crashed, or a scenario step failed;
            130, 143 interrupted by SIGINT, SIGTERM.
The meanings are the project's one table (README.md, "Exit codes").
USAGE
}

while [ $# -gt 0 ]; do
  case "$1" in
    --method) method="$2"; shift 2 ;;
    --episodes) episodes="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --batches) eval_batches="$2"; shift 2 ;;
    --speed) speed="$2"; shift 2 ;;
    --experts) experts="$2"; shift 2 ;;
    --port) port="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --no-build) skip_build=1; shift ;;
    --keep) keep=1; shift ;;
    --log-world) log_world=1; shift ;;
    --render) render=1; log_world=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "launch: unknown option '$1'" >&2; usage >&2; exit 64 ;;
  esac
done

# At most nine digits, so that the shell's own arithmetic cannot overflow.
is_uint() { [[ "$1" =~ ^[0-9]{1,9}$ ]]; }
IFS=',' read -r -a methods <<<"$method"
[ ${#methods[@]} -ge 1 ] || { echo "launch: --method is empty" >&2; exit 64; }
for m in "${methods[@]}"; do
  case "$m" in memtirl|emmlirl|dpmbirl|maxent) ;; *) echo "launch: unknown method '$m'" >&2; exit 64 ;; esac
done
is_uint "$episodes" && [ "$episodes" -ge 1 ] || { echo "launch: --episodes: '$episodes' is not an integer >= 1" >&2; exit 64; }
is_uint "$seeds" && [ "$seeds" -ge 1 ] || { echo "launch: --seeds: '$seeds' is not an integer >= 1" >&2; exit 64; }
is_uint "$eval_batches" && [ "$eval_batches" -ge 1 ] || { echo "launch: --batches: '$eval_batches' is not an integer >= 1" >&2; exit 64; }
is_uint "$port" && [ "$port" -ge 1024 ] && [ "$port" -le 65535 ] || { echo "launch: --port: '$port' is not an integer in 1024..65535" >&2; exit 64; }
[[ "$speed" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "launch: --speed: '$speed' is not a non-negative decimal number" >&2; exit 64; }
[ -r "$experts" ] || { echo "launch: cannot read --experts '$experts'" >&2; exit 66; }

url="udpm://239.255.76.67:${port}?ttl=0"
export LCM_DEFAULT_URL="$url"
[ -n "$out" ] || out="$here/out/run-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$out/logs"
out="$(cd "$out" && pwd)"

say() { printf '[launch %s] %s\n' "$(date +%H:%M:%S)" "$*"; }

if [ "$skip_build" -eq 0 ]; then
  say "installing missing packages and building (log: $out/logs/build.log)"
  {
    bash "$here/tools/install-deps.sh" &&
    cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release &&
    cmake --build "$build" -j"$(nproc)"
  } >"$out/logs/build.log" 2>&1 || { tail -30 "$out/logs/build.log" >&2; say "build failed"; exit 70; }
fi
bin="$build/bin"
for exe in memtirl-sim memtirl-learner memtirl-executor memtirl-solve memtirl memtirl-lcm-wait memtirl-bus-key; do
  [ -x "$bin/$exe" ] || { say "missing $bin/$exe (build incomplete?)"; exit 70; }
done

# A fresh bus key for this run (mode 0600, docs/security.md): every process
# signs what it sends and refuses what was not signed with it.
rm -f "$out/bus.key"
"$bin/memtirl-bus-key" "$out/bus.key" || { say "cannot create the bus key $out/bus.key"; exit 2; }
export MEMTIRL_KEY_FILE="$out/bus.key"

# --- process management -------------------------------------------------------
declare -A PIDS=()
declare -A LOGS=()

start_proc() {  # name, command...
  local name="$1"; shift
  local log="$out/logs/$name.log"
  # setsid: each daemon in its own process group, so that Ctrl-C reaches only
  # this script, which then stops them in order.
  setsid "$@" >"$log" 2>&1 </dev/null &
  PIDS[$name]=$!
  LOGS[$name]=$log
}

report_crash() {  # name
  local name="$1"
  say "process '$name' (pid ${PIDS[$name]}) died; last lines of ${LOGS[$name]}:"
  tail -20 "${LOGS[$name]}" | sed 's/^/    /' >&2
}

check_alive() {
  local name
  for name in "${!PIDS[@]}"; do
    if ! kill -0 "${PIDS[$name]}" 2>/dev/null; then
      report_crash "$name"
      return 1
    fi
  done
}

stop_all() {
  local name pid
  for name in executor learner sim logger; do
    pid="${PIDS[$name]:-}"
    [ -n "$pid" ] || continue
    kill -TERM "$pid" 2>/dev/null || true
  done
  for _ in $(seq 1 30); do
    local alive=0
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.1
  done
  for pid in "${PIDS[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  PIDS=()
}

interrupted=0
trap 'interrupted=1; say "interrupted; stopping"; stop_all; exit 130' INT
trap 'interrupted=1; say "interrupted; stopping"; stop_all; exit 143' TERM
trap 'stop_all' EXIT

wait_ready() {  # channel, timeout
  "$bin/memtirl-lcm-wait" --lcm-url "$url" --timeout "$2" "$1" >/dev/null 2>&1
}

# run_step name command...: runs a scenario step in the foreground while
# watching the daemons; a daemon crash stops the run.
run_step() {
  local name="$1"; shift
  local log="$out/logs/$name.log"
  "$@" >"$log" 2>&1 </dev/null &
  local pid=$!
  while kill -0 "$pid" 2>/dev/null; do
    if ! check_alive; then
      kill -TERM "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || true
      exit 79
    fi
    sleep 0.5
  done
  local rc=0
  wait "$pid" || rc=$?
  if [ $rc -ne 0 ]; then
    say "step '$name' failed (exit $rc); last lines of $log:"
    tail -20 "$log" | sed 's/^/    /' >&2
    exit 79
  fi
}

# --- the scenario ---------------------------------------------------------------

t_start=$(date +%s)
say "run folder $out; LCM $url"

# WORLD_STATE runs at the simulator's fixed rate, tens of times real time at
# speed 0: recording it would dominate the log, so the logger skips it.
if [ "$log_world" -eq 1 ]; then
  start_proc logger lcm-logger --lcm-url="$url" --force --quiet "$out/memtirl.lcmlog"
else
  start_proc logger lcm-logger --lcm-url="$url" --force --quiet --invert-channels \
    --channel='WORLD_STATE' "$out/memtirl.lcmlog"
fi
start_proc sim "$bin/memtirl-sim" --lcm-url "$url" --speed "$speed" --seed 1
start_proc learner "$bin/memtirl-learner" --lcm-url "$url" --store "$out/store" \
  --experts "$experts" --evaluate-labels
for pair in sim:SIM_STATUS learner:LEARNER_STATUS; do
  name="${pair%%:*}"; channel="${pair#*:}"
  if ! wait_ready "$channel" 20; then
    check_alive || exit 79
    say "$name did not report on $channel within 20 s"; exit 79
  fi
  say "$name ready"
done
check_alive || exit 79

say "computing the experts' policy tables"
run_step solve "$bin/memtirl-solve" --experts "$experts" --model-out "$out/experts.model"

say "expert demonstrates $episodes episodes"
run_step expert "$bin/memtirl-executor" --lcm-url "$url" --mode expert \
  --model "$out/experts.model" --experts "$experts" --episodes "$episodes" --seed 1000
grep -E "published|demonstrations" "$out/logs/expert.log" | tail -2 | sed 's/^/    /' || true

table_csv="$out/table1-runs.csv"
rm -f "$table_csv"

evaluate() {  # label, model file, seed
  local label="$1" model="$2" seed="$3"
  # Learned behaviours are named behaviour-<d>; for the table each is matched
  # to the expert whose policy table it agrees with on the most states.
  "$bin/memtirl-sort-table" --lcm-url "$url" --csv "$table_csv" --label "$label" \
    --seed "$seed" --count-from-model "$model" --match-experts "$out/experts.model" "$model" \
    --timeout 1200 >"$out/logs/table-$label-$seed.log" 2>&1 &
  local tpid=$!
  sleep 0.3  # the recorder must be subscribed before the first outcome (tens of seconds away)
  run_step "evaluate-$label-$seed" "$bin/memtirl-executor" --lcm-url "$url" --mode evaluate \
    --model "$model" --batches "$eval_batches" --seed "$seed"
  if ! wait "$tpid"; then
    say "SORT_OUTCOME of $label (seed $seed) missing; see $out/logs/table-$label-$seed.log"; exit 79
  fi
}

for m in "${methods[@]}"; do
  say "learning with $m (progress in $out/logs/learn-$m.log)"
  "$bin/memtirl-lcm-wait" --lcm-url "$url" --timeout 1800 --save "$out/learned-$m.model" \
    LEARNED_MODEL >"$out/logs/capture-$m.log" 2>&1 &
  cpid=$!
  sleep 0.3  # the capture must be subscribed before the model can be published
  run_step "learn-$m" "$bin/memtirl" learn --lcm-url "$url" --method "$m" --wait --timeout 1800
  wait "$cpid" || { say "no LEARNED_MODEL captured for $m"; exit 79; }
  sed 's/^/    /' "$out/logs/learn-$m.log" | tail -40
done

for seed in $(seq 1 "$seeds"); do
  say "evaluating the experts (seed $seed, $eval_batches batches each)"
  evaluate Expert "$out/experts.model" "$seed"
  for m in "${methods[@]}"; do
    say "evaluating $m's learned behaviours (seed $seed)"
    evaluate "$m" "$out/learned-$m.model" "$seed"
  done
done

# Mean over seeds of each (label, behaviour); precision and recall from the
# mean counts, as the paper's table does. Learned rows also show how far their
# precision and recall are from the expert they were matched to.
awk -F, -v md="$out/table1.md" -v csv="$out/table1.csv" '
  NR == 1 { next }
  { key = $1 SUBSEP $13 SUBSEP $2
    if (!(key in n)) { order[++k] = key }
    n[key]++; tp[key] += $6; fp[key] += $7; fn[key] += $8; tn[key] += $9
    cyc[key] += $12; fail[key] += $11 }
  END {
    for (i = 1; i <= k; i++) {
      key = order[i]; c = n[key]
      T[key] = tp[key]/c; F[key] = fp[key]/c; N[key] = fn[key]/c; G[key] = tn[key]/c
      P[key] = (T[key] + F[key]) > 0 ? 100 * T[key] / (T[key] + F[key]) : 0
      R[key] = (T[key] + N[key]) > 0 ? 100 * T[key] / (T[key] + N[key]) : 0
      split(key, part, SUBSEP)
      if (part[1] == "Expert") { EP[part[2]] = P[key]; ER[part[2]] = R[key] }
    }
    print "| | Behaviour | (TP, FP, FN, TN) | P %, R % | vs expert: dP, dR (points) | failed actions | pick-place cycles |" > md
    print "|---|---|---|---|---|---|---|" > md
    print "label,behaviour,matched_expert,seeds,tp,fp,fn,tn,precision,recall,d_precision,d_recall,failed_actions,pick_place_cycles" > csv
    for (i = 1; i <= k; i++) {
      key = order[i]; split(key, part, SUBSEP); c = n[key]
      name = part[1] == "Expert" ? part[2] : part[2] " (" part[3] ")"
      if (part[1] != "Expert" && (part[2] in EP)) {
        dP = P[key] - EP[part[2]]; dR = R[key] - ER[part[2]]
        delta = sprintf("%+.1f, %+.1f", dP, dR); dcsv = sprintf("%.2f,%.2f", dP, dR)
      } else { delta = "-"; dcsv = "," }
      printf "| %s | %s | (%.1f, %.1f, %.1f, %.1f) | %.1f, %.1f | %s | %.1f | %.1f |\n", part[1], name, T[key], F[key], N[key], G[key], P[key], R[key], delta, fail[key]/c, cyc[key]/c > md
      printf "%s,%s,%s,%d,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%s,%.2f,%.2f\n", part[1], part[3], part[2], c, T[key], F[key], N[key], G[key], P[key], R[key], dcsv, fail[key]/c, cyc[key]/c > csv
    }
  }' "$table_csv"

echo
say "sorting outcomes (mean over $seeds seed(s), $eval_batches batches of onions per behaviour):"
cat "$out/table1.md"
# The same table as a bar chart beside it (tools/table/table1-chart.gp).
if gnuplot -e "csv='$out/table1.csv'; out='$out/table1'" "$here/tools/table/table1-chart.gp" >"$out/logs/table1-chart.log" 2>&1; then
  say "saved $out/table1.png and $out/table1.pdf"
else
  say "the table1 bar chart failed (gnuplot; see $out/logs/table1-chart.log)"
fi
echo
say "saved $out/table1.md and $out/table1.csv; LCM log $out/memtirl.lcmlog"

# --render (memtirl-render, docs/render.md): after the run, so it costs the run nothing.
if [ "$render" -eq 1 ]; then
  # The processes stop first (unless --keep): the logger then stops appending
  # idle world states and the simulator no longer competes for the CPU.
  [ "$keep" -eq 1 ] || stop_all
  say "rendering the recorded cell into $out/render (log: $out/logs/render.log)"
  if "$bin/memtirl-render" --key-file "$out/bus.key" --out "$out/render" \
       --octomap-png "$out/render/workspace.png" "$out/memtirl.lcmlog" >"$out/logs/render.log" 2>&1; then
    sed 's/^/    /' "$out/logs/render.log"
  else
    say "memtirl-render failed (exit $?); last lines of $out/logs/render.log:"
    tail -5 "$out/logs/render.log" | sed 's/^/    /' >&2
  fi
fi
say "done in $(( $(date +%s) - t_start )) s"

if [ "$keep" -eq 1 ]; then
  say "--keep: processes still running on $url (tools/lcm-spy.sh --lcm-url '$url'; for memtirl status: export MEMTIRL_KEY_FILE=$out/bus.key); Ctrl-C stops them"
  while check_alive; do sleep 1; done
  exit 79
fi
