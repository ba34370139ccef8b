#!/usr/bin/env bash
# memtirl main job: starts the simulator, the learner daemon and lcm-logger,
# waits until each reports ready, runs the scenario and shuts everything down
# on every way out (done, a failed step, a crashed daemon, Ctrl-C, SIGTERM,
# SIGHUP): no process of the run is left behind.
#
# Default scenario: the expert demonstrates 64 episodes -> the learner runs
# ME-MTIRL -> the executor evaluates the experts and each learned behaviour on
# seeded batches -> the sorting table is printed and saved (Markdown and CSV).
# The simulator runs in lockstep unless --speed is given, so the same options
# give the same demonstrations, models and table on any machine, at any load.
#
# Every child runs in its own process group (setsid), recorded in KIDS; the
# EXIT trap stops every group, steps first, then the daemons, and waits for
# them. Waits are background jobs waited on with `wait`, which a trapped
# signal interrupts at once.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

method=memtirl
episodes=64
seeds=5
speed=""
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

options (a value may also be given as --option=VALUE):
  --method LIST     learning methods, comma-separated, each learning from the same
                    demonstrations: memtirl (default), emmlirl, dpmbirl, maxent
  --episodes N      expert demonstrations to record (default $episodes)
  --seeds K         evaluation seeds: each behaviour runs on K seeded sets of
                    batches and the table averages them (default $seeds, as the
                    paper averaged 5 trials; one seed of 24 onions moves a
                    behaviour's recall by 8 points per onion)
  --batches B       batches of 8 onions per behaviour and seed (default $eval_batches)
  --speed S         run the simulator in real time instead of lockstep: S times
                    real time, at most 1000; 0 = as fast as possible with the
                    simulator's idle clock (--idle-realtime). Default: lockstep,
                    where simulated time advances only as the executor allows, so
                    the run does not depend on the machine's speed or load
  --experts FILE    expert behaviours (default config/experts.ini)
  --port P          LCM UDP port; the URL is udpm://239.255.76.67:P?ttl=0 (default $port).
                    Refused when another memtirl system is heard on it
  --out DIR         where logs, the LCM log, the store, the tables and this
                    run's bus key (bus.key, mode 0600) go
                    (default out/run-YYYYmmdd-HHMMSS)
  --build DIR       build folder (default build/)
  --no-build        do not install packages or build; use the existing build folder
  --log-world       also record WORLD_STATE (large: it runs at the simulator's
                    fixed rate, many times real time)
  --render          record WORLD_STATE (as --log-world) and, after the run,
                    draw it with memtirl-render: one MP4 per simulator run
                    and the workspace map as PNG in DIR/render (the run
                    itself is not slowed: rendering starts after it)
  --keep            leave the processes running for inspection when done
                    (Ctrl-C then stops them)
  -h, --help        this text

exit codes: 0 success; 64 bad command line (unknown option, missing or bad value);
            66 --experts cannot be read; 69 another memtirl system is talking on
            --port; 70 build or dependency failure; 73 --out cannot be created;
            78 --experts is not a valid behaviours file;
            79 a process failed to start or crashed, or a scenario step failed;
            129, 130, 143 interrupted by SIGHUP, SIGINT, SIGTERM.
The meanings are the project's one table (README.md, "Exit codes").
USAGE
}

options=(--method --episodes --seeds --batches --speed --experts --port --out --build
         --no-build --keep --log-world --help)
usage_error() {
  echo "launch: $*" >&2
  echo "launch: 'tools/launch.sh --help' lists the options" >&2
  exit 64
}
# value OPTION ARGS...: the option's value, which must be there.
value() {
  [ $# -ge 2 ] || usage_error "option '$1' needs a value"
  case "$2" in -*) [ "$1" = --speed ] || usage_error "option '$1' needs a value, got the option '$2'" ;; esac
  printf '%s' "$2"
}
unknown_option() {
  local o hint=""
  for o in "${options[@]}"; do
    case "$o" in "$1"*|"${1%s}") hint="${hint:+$hint or }$o" ;; esac
  done
  usage_error "unknown option '$1'${hint:+ (did you mean $hint?)}"
}

while [ $# -gt 0 ]; do
  case "$1" in
    --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}" ;;
  esac
  case "$1" in
    --method) method="$(value "$@")"; shift 2 ;;
    --episodes) episodes="$(value "$@")"; shift 2 ;;
    --seeds) seeds="$(value "$@")"; shift 2 ;;
    --batches) eval_batches="$(value "$@")"; shift 2 ;;
    --speed) speed="$(value "$@")"; shift 2 ;;
    --experts) experts="$(value "$@")"; shift 2 ;;
    --port) port="$(value "$@")"; shift 2 ;;
    --out) out="$(value "$@")"; shift 2 ;;
    --build) build="$(value "$@")"; shift 2 ;;
    --no-build) skip_build=1; shift ;;
    --keep) keep=1; shift ;;
    --log-world) log_world=1; shift ;;
    --render) render=1; log_world=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) unknown_option "$1" ;;
  esac
done

# At most nine digits, so that the shell's own arithmetic cannot overflow.
is_uint() { [[ "$1" =~ ^[0-9]{1,9}$ ]]; }
IFS=',' read -r -a methods <<<"$method"
[ ${#methods[@]} -ge 1 ] || usage_error "--method is empty"
for m in "${methods[@]}"; do
  case "$m" in memtirl|emmlirl|dpmbirl|maxent) ;; *) usage_error "--method: unknown method '$m' (memtirl, emmlirl, dpmbirl, maxent)" ;; esac
done
is_uint "$episodes" && [ "$episodes" -ge 1 ] || usage_error "--episodes: '$episodes' is not an integer >= 1"
is_uint "$seeds" && [ "$seeds" -ge 1 ] || usage_error "--seeds: '$seeds' is not an integer >= 1"
is_uint "$eval_batches" && [ "$eval_batches" -ge 1 ] || usage_error "--batches: '$eval_batches' is not an integer >= 1"
is_uint "$port" && [ "$port" -ge 1024 ] && [ "$port" -le 65535 ] || usage_error "--port: '$port' is not an integer in 1024..65535"
if [ -n "$speed" ]; then
  [[ "$speed" =~ ^[0-9]{1,4}([.][0-9]{1,6})?$ ]] && awk -v s="$speed" 'BEGIN { exit !(s <= 1000) }' ||
    usage_error "--speed: '$speed' is not a decimal number in [0, 1000]"
fi
[ -f "$experts" ] && [ -r "$experts" ] || { echo "launch: cannot read --experts '$experts'" >&2; exit 66; }
experts="$(cd "$(dirname "$experts")" && pwd)/$(basename "$experts")"
if [ "$skip_build" -eq 1 ] && [ ! -d "$build/bin" ]; then
  echo "launch: --no-build: '$build' has no bin/ folder (build first, or drop --no-build)" >&2; exit 70
fi

url="udpm://239.255.76.67:${port}?ttl=0"
export LCM_DEFAULT_URL="$url"
[ -n "$out" ] || out="$here/out/run-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$out/logs" 2>/dev/null || { echo "launch: cannot create --out '$out'" >&2; exit 73; }
out="$(cd "$out" && pwd)"

say() { printf '[launch %s] %s\n' "$(date +%H:%M:%S)" "$*"; }

# --- process management -------------------------------------------------------
declare -A KIDS=()   # name -> pid, which is also its process group id (setsid)
declare -A LOGS=()
declare -a ORDER=()    # start order
DAEMONS=(logger sim learner)

# spawn NAME LOG COMMAND...: starts COMMAND in its own process group.
spawn() {
  local name="$1" log="$2"; shift 2
  setsid "$@" >"$log" 2>&1 </dev/null &
  KIDS[$name]=$!
  LOGS[$name]=$log
  ORDER+=("$name")
}

# nap SECONDS: a sleep that a trapped signal interrupts (and stop_all ends).
nap_pid=""
nap() {
  sleep "$1" &
  nap_pid=$!
  wait "$nap_pid" || true
  nap_pid=""
}

# finish NAME: waits for NAME and returns its exit status; a signal trapped
# meanwhile interrupts the wait (and the trap ends the run).
finish() {
  local pid="${KIDS[$1]}" rc=0
  wait "$pid" || rc=$?
  unset "KIDS[$1]"
  return $rc
}

# The lines of a log that say what went wrong, then its last lines, without
# blank lines and repeated progress noise (OctoMap prints " done." lines).
log_excerpt() {  # log
  local log="$1" errs
  if [ ! -s "$log" ]; then echo "    (its log $log is empty)" >&2; return; fi
  errs=$(grep -aiE 'error|cannot|refus|abort|assert|fatal|segmentation|terminat|invalid|unable|exception|not found|no such|denied|failed( [^0-9]|[^ 0-9]|$)' "$log" | tail -n 8 || true)
  if [ -n "$errs" ]; then
    echo "    errors in $log:" >&2
    printf '%s\n' "$errs" | sed 's/^/      /' >&2
  fi
  echo "    last lines of $log:" >&2
  grep -avE '^[[:space:]]*(done\.?)?[[:space:]]*$' "$log" | uniq | tail -n 12 | sed 's/^/      /' >&2 || true
}

# how_it_ended STATUS: "exited with 3" or "was killed by signal 9 (KILL)".
how_it_ended() {
  if [ "$1" -gt 128 ] && [ "$1" -lt 160 ]; then
    echo "was killed by signal $(( $1 - 128 )) ($(kill -l $(( $1 - 128 )) 2>/dev/null || echo '?'))"
  else
    echo "exited with $1"
  fi
}

report_crash() {  # name
  local name="$1" pid="${KIDS[$1]}" rc=0
  wait "$pid" 2>/dev/null || rc=$?
  unset "KIDS[$name]"
  say "process '$name' (pid $pid) $(how_it_ended "$rc")"
  log_excerpt "${LOGS[$name]}"
}

check_alive() {
  local name
  for name in "${DAEMONS[@]}"; do
    [ -n "${KIDS[$name]:-}" ] || continue
    if ! kill -0 "${KIDS[$name]}" 2>/dev/null; then
      report_crash "$name"
      return 1
    fi
  done
}

stop_all() {
  local name pid i any
  [ -z "$nap_pid" ] || kill "$nap_pid" 2>/dev/null || true
  # Steps and helpers first (newest first), then the daemons; the logger last,
  # so that it records the end of the run.
  for (( i=${#ORDER[@]}-1; i>=0; i-- )); do
    name="${ORDER[$i]}"
    case " ${DAEMONS[*]} " in *" $name "*) continue ;; esac
    pid="${KIDS[$name]:-}"
    [ -n "$pid" ] && kill -TERM -- "-$pid" 2>/dev/null || true
  done
  for name in learner sim logger; do
    pid="${KIDS[$name]:-}"
    [ -n "$pid" ] && kill -TERM -- "-$pid" 2>/dev/null || true
  done
  for _ in $(seq 1 30); do
    any=0
    for pid in "${KIDS[@]}"; do kill -0 -- "-$pid" 2>/dev/null && any=1; done
    [ $any -eq 0 ] && break
    sleep 0.1
  done
  for pid in "${KIDS[@]}"; do kill -KILL -- "-$pid" 2>/dev/null || true; done
  for pid in "${KIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  KIDS=()
}

on_signal() {  # exit status, signal name
  trap '' INT TERM HUP
  say "interrupted by SIG$2; stopping"
  exit "$1"
}
trap 'on_signal 130 INT' INT
trap 'on_signal 143 TERM' TERM
trap 'on_signal 129 HUP' HUP
trap 'trap "" INT TERM HUP; stop_all' EXIT

# run_step NAME COMMAND...: runs a scenario step while watching the daemons; a
# daemon crash or a failed step stops the run (and the EXIT trap everything).
run_step() {
  local name="$1"; shift
  local log="$out/logs/$name.log"
  spawn "$name" "$log" "$@"
  local pid="${KIDS[$name]}"
  while kill -0 "$pid" 2>/dev/null; do
    check_alive || exit 79
    nap 0.2
  done
  local rc=0
  finish "$name" || rc=$?
  if [ $rc -ne 0 ]; then
    say "step '$name' failed: it $(how_it_ended "$rc")"
    log_excerpt "$log"
    exit 79
  fi
}

if [ "$skip_build" -eq 0 ]; then
  say "installing missing packages and building (log: $out/logs/build.log)"
  spawn build "$out/logs/build.log" bash -c '
    bash "$1/tools/install-deps.sh" &&
    cmake -S "$1" -B "$2" -DCMAKE_BUILD_TYPE=Release &&
    cmake --build "$2" -j"$(nproc)"' build "$here" "$build"
  finish build || { tail -30 "$out/logs/build.log" >&2; say "build failed"; exit 70; }
fi
bin="$build/bin"
for exe in memtirl-sim memtirl-learner memtirl-executor memtirl-solve memtirl memtirl-lcm-wait \
           memtirl-bus-key memtirl-sort-table; do
  [ -x "$bin/$exe" ] || { say "missing $bin/$exe (build incomplete?)"; exit 70; }
done

t_start=$(date +%s)

# The experts file is read by the solver, the learner and the executor: check
# it once, here, before anything starts.
spawn solve "$out/logs/solve.log" "$bin/memtirl-solve" --experts "$experts" --model-out "$out/experts.model"
rc=0; finish solve || rc=$?
if [ $rc -ne 0 ]; then
  say "--experts '$experts' is not a valid behaviours file:"
  log_excerpt "$out/logs/solve.log"
  case $rc in 65|66|78) exit 78 ;; *) exit 79 ;; esac
fi

# Two systems on one port would share one bus (and a learner would train on
# both runs' demonstrations): listen for a moment for anyone's status first.
# Every memtirl process publishes one at least once a second, signed or not.
spawn port-probe "$out/logs/port-probe.log" timeout 1.5 lcm-logger --lcm-url="$url" --quiet \
  --channel='.*_STATUS' "$out/logs/port-probe.lcmlog"
finish port-probe || true
if [ -s "$out/logs/port-probe.lcmlog" ]; then
  say "another memtirl system is talking on port $port (status messages heard on $url):" \
      "stop it or choose another --port"
  exit 69
fi
rm -f "$out/logs/port-probe.lcmlog"

# A fresh bus key for this run (mode 0600, docs/security.md): every process
# signs what it sends and refuses what was not signed with it.
rm -f "$out/bus.key"
"$bin/memtirl-bus-key" "$out/bus.key" || { say "cannot create the bus key $out/bus.key"; exit 73; }
export MEMTIRL_KEY_FILE="$out/bus.key"

wait_ready() {  # channel, timeout
  spawn "wait-$1" /dev/null "$bin/memtirl-lcm-wait" --lcm-url "$url" --timeout "$2" "$1"
  finish "wait-$1"
}

# --- the scenario ---------------------------------------------------------------

say "run folder $out; LCM $url"

# WORLD_STATE runs at the simulator's fixed rate, tens of times real time:
# recording it would dominate the log, so the logger skips it.
if [ "$log_world" -eq 1 ]; then
  spawn logger "$out/logs/logger.log" lcm-logger --lcm-url="$url" --force --quiet "$out/memtirl.lcmlog"
else
  spawn logger "$out/logs/logger.log" lcm-logger --lcm-url="$url" --force --quiet --invert-channels \
    --channel='WORLD_STATE' "$out/memtirl.lcmlog"
fi
if [ -n "$speed" ]; then
  clock=(--speed "$speed")
  say "simulator in real time at speed $speed (not lockstep: results depend on the machine's load)"
else
  clock=(--lockstep)
fi
spawn sim "$out/logs/sim.log" "$bin/memtirl-sim" --lcm-url "$url" "${clock[@]}" --seed 1
spawn learner "$out/logs/learner.log" "$bin/memtirl-learner" --lcm-url "$url" --store "$out/store" \
  --experts "$experts" --evaluate-labels
for pair in sim:SIM_STATUS learner:LEARNER_STATUS; do
  name="${pair%%:*}"; channel="${pair#*:}"
  if ! wait_ready "$channel" 20; then
    check_alive || exit 79
    say "$name did not report on $channel within 20 s"; log_excerpt "${LOGS[$name]}"; exit 79
  fi
  say "$name ready"
done
check_alive || exit 79

# Fixed demo ids: the learner's store and model then do not depend on when
# the run started.
say "expert demonstrates $episodes episodes"
run_step expert "$bin/memtirl-executor" --lcm-url "$url" --mode expert \
  --model "$out/experts.model" --experts "$experts" --episodes "$episodes" --seed 1000 \
  --demo-id-base 1
grep -E "published|demonstrations" "$out/logs/expert.log" | tail -2 | sed 's/^/    /' || true

table_csv="$out/table1-runs.csv"
rm -f "$table_csv"

evaluate() {  # label, model file, seed
  local label="$1" model="$2" seed="$3"
  # Learned behaviours are named behaviour-<d>; for the table each is matched
  # to the expert whose policy table it agrees with on the most states.
  local table="table-$label-$seed"
  spawn "$table" "$out/logs/$table.log" "$bin/memtirl-sort-table" --lcm-url "$url" \
    --csv "$table_csv" --label "$label" --seed "$seed" --count-from-model "$model" \
    --match-experts "$out/experts.model" "$model" --timeout 1200
  # The recorder must be subscribed before the first outcome (seconds away).
  nap 0.3
  run_step "evaluate-$label-$seed" "$bin/memtirl-executor" --lcm-url "$url" --mode evaluate \
    --model "$model" --batches "$eval_batches" --seed "$seed"
  if ! finish "$table"; then
    say "SORT_OUTCOME of $label (seed $seed) missing"; log_excerpt "$out/logs/$table.log"; exit 79
  fi
}

for m in "${methods[@]}"; do
  say "learning with $m (progress in $out/logs/learn-$m.log)"
  spawn "capture-$m" "$out/logs/capture-$m.log" "$bin/memtirl-lcm-wait" --lcm-url "$url" \
    --timeout 1800 --save "$out/learned-$m.model" LEARNED_MODEL
  nap 0.3  # the capture must be subscribed before the model can be published
  run_step "learn-$m" "$bin/memtirl" learn --lcm-url "$url" --method "$m" --wait --timeout 1800
  finish "capture-$m" || { say "no LEARNED_MODEL captured for $m"; log_excerpt "$out/logs/capture-$m.log"; exit 79; }
  # The whole summary (count, objective, ILE, every behaviour's weights,
  # mixture and policy), whatever its length; the progress lines stay in the log.
  sed -n '/^model [0-9]* (method /,$p' "$out/logs/learn-$m.log" | sed 's/^/    /'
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
  while check_alive; do nap 1; done
  exit 79
fi
