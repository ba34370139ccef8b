#!/usr/bin/env bash
# memtirl fleet: K work cells and one learner, each in its own Linux network
# namespace, as they would be K hosts and a learning server on one LAN
# (docs/deployment.md).
#
# Topology: the learner's namespace holds a bridge; each cell's namespace is
# joined to it by a veth pair. A cell's simulator and executor talk on the
# cell's own bus (ttl=0: nothing of it leaves the cell, and every process
# there keeps its local-only filter). memtirl-bus-relay copies the cell's
# DEMONSTRATION, DEMONSTRATION_LABEL and EXECUTOR_STATUS to the fleet bus
# (ttl=1: one hop, the bridge; --multi-host) and LEARNED_MODEL and
# LEARNER_STATUS back; the learner and the CLI are on the fleet bus only.
# Every message is signed with one run key. Each cell demonstrates with its
# own seed and its own expert (cell k runs behaviour (k-1) mod B of
# --experts only), and its demonstrations carry it: demo_id and sender_id
# start at k * 10^9 + 1. After learning, the per-cell view tells which
# learned behaviour each cell's demonstrations were assigned to, and each
# cell evaluates every learned behaviour in its own simulator.
#
# The namespaces have no link to the host's network: no packet of the run
# can leave them. Everything is torn down on every way out (the EXIT trap
# stops each process it started, by pid, then deletes the namespaces).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cells=2
episodes=16
steps=50
cut=""
method=memtirl
build="$here/build"
out=""
experts="$here/config/experts.ini"
batches=1
evaluate=1
cell_port=7667
fleet_port=7668

usage() {
  cat <<USAGE
usage: tools/fleet.sh [options]       (as root: it makes network namespaces)
Runs K work cells (simulator + executor + relay, each cell in its own network
namespace) and one learner (its own namespace) joined by veth pairs and a
bridge; the learner learns one model from all cells and each cell evaluates
every learned behaviour. Build first (cmake --build build).

options (a value may also be given as --option=VALUE):
  --cells K        work cells, 1..16 (default $cells); cell k demonstrates
                   behaviour (k-1) mod B of --experts
  --episodes N     demonstrations per cell, 1..100000 (default $episodes)
  --steps T        MDP steps per demonstration and the learner's horizon, 4..1000
                   (default $steps)
  --method M       learning method (default $method)
  --batches B      evaluation batches per behaviour and cell, 1..1000 (default $batches)
  --no-evaluate    stop after learning and the per-cell view
  --cut K:AFTER:FOR  take cell K's link down AFTER seconds into the demonstrations
                   for FOR seconds (integers), then up again: the cell keeps
                   running on its own bus; what it published meanwhile is lost and
                   shown as the cell's gap (published - held) in the per-cell view
  --experts FILE   expert behaviours (default config/experts.ini)
  --build DIR      build folder holding bin/ (default build/)
  --out DIR        run folder (default out/fleet-<date>): logs, key, store, model,
                   fleet.txt (the per-cell view) and table-cell<k>.csv
  -h, --help       this text

exit codes: 0 success; 64 bad command line; 66 --experts cannot be read;
            69 network namespaces cannot be made here (not root, or no
            'ip netns'): nothing was started; 70 a binary is missing;
            73 --out cannot be created; 79 a process failed or a step
            timed out; 130, 143 interrupted by SIGINT, SIGTERM.
The meanings are the project's one table (README.md, "Exit codes").
USAGE
}
usage_error() { echo "fleet: $*" >&2; echo "fleet: 'tools/fleet.sh --help' lists the options" >&2; exit 64; }
value() { [ $# -ge 2 ] || usage_error "option '$1' needs a value"; printf '%s' "$2"; }
while [ $# -gt 0 ]; do
  case "$1" in --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}" ;; esac
  case "$1" in
    --cells) cells="$(value "$@")"; shift 2 ;;
    --episodes) episodes="$(value "$@")"; shift 2 ;;
    --steps) steps="$(value "$@")"; shift 2 ;;
    --method) method="$(value "$@")"; shift 2 ;;
    --batches) batches="$(value "$@")"; shift 2 ;;
    --no-evaluate) evaluate=0; shift ;;
    --cut) cut="$(value "$@")"; shift 2 ;;
    --experts) experts="$(value "$@")"; shift 2 ;;
    --build) build="$(value "$@")"; shift 2 ;;
    --out) out="$(value "$@")"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) usage_error "unknown option '$1'" ;;
  esac
done
in_range() { [[ "$1" =~ ^[0-9]{1,6}$ ]] && [ "$1" -ge "$2" ] && [ "$1" -le "$3" ]; }
in_range "$cells" 1 16 || usage_error "--cells: '$cells' is not an integer in 1..16"
in_range "$episodes" 1 100000 || usage_error "--episodes: '$episodes' is not an integer in 1..100000"
in_range "$steps" 4 1000 || usage_error "--steps: '$steps' is not an integer in 4..1000"
if [ -n "$cut" ]; then
  IFS=: read -r cut_cell cut_after cut_for <<< "$cut"
  in_range "${cut_cell:-x}" 1 "$cells" && in_range "${cut_after:-x}" 0 100000 && in_range "${cut_for:-x}" 1 100000 \
    && [ "$cut" = "$cut_cell:$cut_after:$cut_for" ] \
    || usage_error "--cut: '$cut' is not K:AFTER:FOR with K a cell (1..$cells) and whole seconds"
fi
in_range "$batches" 1 1000 || usage_error "--batches: '$batches' is not an integer in 1..1000"
case "$method" in memtirl|emmlirl|dpmbirl|maxent) ;; *) usage_error "--method: unknown method '$method'" ;; esac
[ -r "$experts" ] || { echo "fleet: --experts '$experts' cannot be read" >&2; exit 66; }
bin="$build/bin"
for exe in memtirl-sim memtirl-learner memtirl-executor memtirl-solve memtirl memtirl-lcm-wait \
           memtirl-bus-key memtirl-bus-relay memtirl-sort-table memtirl-log-decode; do
  [ -x "$bin/$exe" ] || { echo "fleet: missing $bin/$exe (build first)" >&2; exit 70; }
done

say() { printf 'fleet: %s\n' "$*"; }
tag="mtf$$"
NS=()
PIDS=()
cleanup() {
  local p
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
  for p in "${NS[@]}"; do ip netns del "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Namespaces first: without them nothing else is started.
if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null || ! ip netns add "$tag-L" 2> /dev/null; then
  echo "fleet: cannot make network namespaces here (needs root and iproute2's 'ip netns'); nothing started" >&2
  exit 69
fi
NS+=("$tag-L")

if [ -z "$out" ]; then out="$here/out/fleet-$(date +%Y%m%d-%H%M%S)"; fi
mkdir -p "$out/logs" || { echo "fleet: cannot create $out" >&2; exit 73; }
out="$(cd "$out" && pwd)"

L="$tag-L"
inL() { ip netns exec "$L" "$@"; }
# The learner's namespace: a bridge with multicast flooded to every port (no
# IGMP snooping: without a querier it would stop forwarding), and the route
# that sends multicast out over it.
inL ip link set lo up
inL ip link add br0 type bridge mcast_snooping 0
inL ip addr add 10.231.0.1/24 dev br0
inL ip link set br0 up
inL ip route add 224.0.0.0/4 dev br0
for k in $(seq 1 "$cells"); do
  ns="$tag-c$k"
  ip netns add "$ns"
  NS+=("$ns")
  ip link add "v$tag$k" netns "$L" type veth peer name eth0 netns "$ns"
  inL ip link set "v$tag$k" master br0 up
  ip netns exec "$ns" ip link set lo up
  # The cell's own group stays on lo, so the cell runs on whatever its uplink does.
  ip netns exec "$ns" ip link set lo multicast on
  ip netns exec "$ns" ip route add 239.255.76.67/32 dev lo
  ip netns exec "$ns" ip addr add "10.231.0.$((10 + k))/24" dev eth0
  ip netns exec "$ns" ip link set eth0 up
  ip netns exec "$ns" ip route add 224.0.0.0/4 dev eth0
done

cell_url="udpm://239.255.76.67:$cell_port?ttl=0"
fleet_url="udpm://239.255.76.68:$fleet_port?ttl=1"
"$bin/memtirl-bus-key" "$out/bus.key" > /dev/null || { echo "fleet: cannot create $out/bus.key" >&2; exit 73; }
export MEMTIRL_KEY_FILE="$out/bus.key"

start() { # NAME NAMESPACE CMD...: a background process, logged, its pid kept
  local name="$1" ns="$2"; shift 2
  ip netns exec "$ns" "$@" > "$out/logs/$name.log" 2>&1 &
  PIDS+=("$!")
}
alive_or_die() { # NAME PID
  kill -0 "$2" 2> /dev/null && return 0
  say "$1 exited early; last lines of $out/logs/$1.log:"; tail -5 "$out/logs/$1.log" >&2; exit 79
}
wait_for() { # NAMESPACE URL TIMEOUT CHANNEL [--multi-host]
  ip netns exec "$1" "$bin/memtirl-lcm-wait" --lcm-url "$2" --timeout "$3" "${@:5}" "$4" > /dev/null 2>&1
}

say "run folder $out; $cells cell(s) in namespaces $tag-c1..c$cells, learner in $L"
say "cell bus $cell_url (each cell its own), fleet bus $fleet_url over bridge 10.231.0.0/24"
start learner "$L" "$bin/memtirl-learner" --lcm-url "$fleet_url" --multi-host --store "$out/store" \
  --experts "$experts" --evaluate-labels --steps "$steps"
wait_for "$L" "$fleet_url" 20 LEARNER_STATUS --multi-host || { alive_or_die learner "${PIDS[-1]}"; say "no LEARNER_STATUS"; exit 79; }

names=()
while IFS= read -r n; do names+=("$n"); done < <(sed -n 's/^\[\(.*\)\][[:space:]]*$/\1/p' "$experts")
[ ${#names[@]} -ge 1 ] || { echo "fleet: no [behaviour] section in $experts" >&2; exit 66; }
EXEC=()
for k in $(seq 1 "$cells"); do
  ns="$tag-c$k"
  b="${names[$(( (k - 1) % ${#names[@]} ))]}"
  # This cell's expert: the one section of --experts, solved to its policy table.
  awk -v want="$b" '/^\[/ { keep = ($0 == "[" want "]") } keep' "$experts" > "$out/cell$k.ini"
  "$bin/memtirl-solve" --experts "$out/cell$k.ini" --model-out "$out/cell$k.model" > "$out/logs/solve$k.log" 2>&1 \
    || { say "memtirl-solve failed for cell $k"; exit 79; }
  start "sim$k" "$ns" "$bin/memtirl-sim" --lcm-url "$cell_url" --lockstep --seed "$k"
  start "relay$k" "$ns" "$bin/memtirl-bus-relay" --cell "$cell_url" --fleet "$fleet_url" --multi-host \
    --name "cell$k" --up DEMONSTRATION --up DEMONSTRATION_LABEL --up EXECUTOR_STATUS \
    --down LEARNED_MODEL --down LEARNER_STATUS
  say "cell $k: expert $b, seed $k, demo ids from $((k * 1000000000 + 1))"
done
for k in $(seq 1 "$cells"); do
  wait_for "$tag-c$k" "$cell_url" 20 SIM_STATUS || { say "cell $k: no SIM_STATUS"; exit 79; }
  # The relay's status arriving on the fleet side proves the cell reaches the learner's namespace.
  wait_for "$L" "$fleet_url" 20 RELAY_STATUS --multi-host || { say "no RELAY_STATUS on the fleet bus"; exit 79; }
done

t0=$(date +%s.%N)
for k in $(seq 1 "$cells"); do
  start "expert$k" "$tag-c$k" "$bin/memtirl-executor" --lcm-url "$cell_url" --mode expert \
    --model "$out/cell$k.model" --experts "$experts" --episodes "$episodes" --steps "$steps" --seed "$((1000 + k))" \
    --demo-id-base "$((k * 1000000000 + 1))"
  EXEC+=("${PIDS[-1]}")
done
if [ -n "$cut" ]; then
  ( sleep "$cut_after"; ip netns exec "$tag-c$cut_cell" ip link set eth0 down
    echo "fleet: cell $cut_cell: link down at $(date +%T)"; sleep "$cut_for"
    ip netns exec "$tag-c$cut_cell" ip link set eth0 up
    echo "fleet: cell $cut_cell: link up at $(date +%T)" ) &
  PIDS+=("$!")
  cut_pid=$!
fi
for k in $(seq 1 "$cells"); do
  wait "${EXEC[$((k - 1))]}" || { say "cell $k's executor failed"; tail -5 "$out/logs/expert$k.log" >&2; exit 79; }
done
t1=$(date +%s.%N)
[ -z "$cut" ] || wait "$cut_pid" || true
published=0
per_cell=""
for k in $(seq 1 "$cells"); do
  # The executor's last line: "steps S, commands C, demonstrations D, ...".
  n=$(sed -n 's/^memtirl-executor: steps .*, demonstrations \([0-9]*\),.*/\1/p' "$out/logs/expert$k.log" | tail -1)
  published=$((published + ${n:-0}))
  per_cell="$per_cell${per_cell:+,}${n:-0}"
done
# Held by the learner: what its status counts once everything has arrived.
held=0
for _ in $(seq 1 "$([ -n "$cut" ] && echo 6 || echo 20)"); do
  held=$(inL "$bin/memtirl" status --lcm-url "$fleet_url" --multi-host 2> /dev/null \
           | sed -n 's/.*demonstrations held \([0-9]*\).*/\1/p;T;q')
  [ "${held:-0}" -ge "$published" ] && break
  sleep 0.5
done
say "cells published $published demonstrations in $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s; the learner holds ${held:-0}"

start logger "$L" lcm-logger --lcm-url="$fleet_url" --quiet --channel='LEARNED_MODEL' "$out/model.lcmlog"
capture_pid=""
ip netns exec "$L" "$bin/memtirl-lcm-wait" --lcm-url "$fleet_url" --multi-host --timeout 600 \
  --save "$out/learned.model" LEARNED_MODEL > "$out/logs/capture.log" 2>&1 &
capture_pid=$!
PIDS+=("$capture_pid")
sleep 0.3
inL "$bin/memtirl" learn --lcm-url "$fleet_url" --multi-host --method "$method" --wait --timeout 600 \
  > "$out/logs/learn.log" 2>&1 || { say "learning failed"; tail -5 "$out/logs/learn.log" >&2; exit 79; }
wait "$capture_pid" || { say "no LEARNED_MODEL captured"; exit 79; }
sleep 0.5
awk '/^model [0-9]* \(method / { p = 1 } p && n < 3 { print "    " $0; n++ }' "$out/logs/learn.log"

# The per-cell view: which learned behaviour each cell's demonstrations went to.
"$bin/memtirl-log-decode" --dump LEARNED_MODEL "$out/model.lcmlog" > "$out/model.json" 2> "$out/logs/decode.log" || true
json=$(tail -1 "$out/model.json")
ids=$(printf '%s' "$json" | grep -o '"demo_ids":\[[^]]*\]' | tr -dc '0-9,\n' | tr ',' '\n')
asg=$(printf '%s' "$json" | grep -o '"assignment":\[[^]]*\]' | tr -dc '0-9,\n' | tr ',' '\n')
nb=$(printf '%s' "$json" | grep -o '"num_behaviours":[0-9]*' | grep -o '[0-9]*$')
[ -n "$ids" ] && [ -n "$nb" ] || { say "cannot read the learned model's assignment (see $out/logs/decode.log)"; exit 79; }
paste -d' ' <(printf '%s\n' "$ids") <(printf '%s\n' "$asg") | awk -v cells="$cells" -v nb="$nb" -v pub="$per_cell" '
  BEGIN { split(pub, published, ",") }
  { c = int($1 / 1000000000); n[c, $2]++; tot[c]++ }
  END {
    printf "| cell | published | held (gap) |"; for (b = 0; b < nb; b++) printf " behaviour-%d |", b; print ""
    printf "|---|---|---|"; for (b = 0; b < nb; b++) printf "---|"; print ""
    for (c = 1; c <= cells; c++) {
      printf "| cell%d | %d | %d (%d) |", c, published[c], tot[c], published[c] - tot[c]; for (b = 0; b < nb; b++) printf " %d |", n[c, b] + 0; print ""
    }
  }' > "$out/fleet.txt"
say "one model, $nb learned behaviour(s); per cell, the demonstrations assigned to each:"
sed 's/^/    /' "$out/fleet.txt"

if [ "$evaluate" = 1 ]; then
  "$bin/memtirl-solve" --experts "$experts" --model-out "$out/experts.model" > "$out/logs/solve.log" 2>&1 \
    || { say "memtirl-solve failed on $experts"; exit 79; }
  for k in $(seq 1 "$cells"); do
    ns="$tag-c$k"
    ip netns exec "$ns" "$bin/memtirl-sort-table" --lcm-url "$cell_url" --csv "$out/table-cell$k.csv" \
      --label "cell$k" --seed "$k" --count-from-model "$out/learned.model" --timeout 600 \
      --match-experts "$out/experts.model" "$out/learned.model" \
      > "$out/logs/table$k.log" 2>&1 &
    PIDS+=("$!")
    tpid=$!
    sleep 0.3
    ip netns exec "$ns" "$bin/memtirl-executor" --lcm-url "$cell_url" --mode evaluate \
      --model "$out/learned.model" --batches "$batches" --seed "$k" > "$out/logs/evaluate$k.log" 2>&1 \
      || { say "cell $k: evaluation failed"; tail -5 "$out/logs/evaluate$k.log" >&2; exit 79; }
    wait "$tpid" || { say "cell $k: SORT_OUTCOME missing"; exit 79; }
    say "cell $k evaluated every learned behaviour ($out/table-cell$k.csv)"
  done
fi
say "done: $published demonstrations from $cells cell(s), $(awk -v n="$published" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", n / (b - a) }')/s while the cells ran (lockstep speed)"
