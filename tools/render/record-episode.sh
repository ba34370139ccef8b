#!/usr/bin/env bash
# Records a short log for memtirl-render: the simulator at --speed 4 (so
# WORLD_STATE comes every 0.05 simulated s: it is capped at 100 Hz wall), the
# experts' policies demonstrating 2 episodes, lcm-logger recording every channel
# (as launch.sh --log-world does). LCM stays on this host (ttl=0).
# usage: tools/render/record-episode.sh OUTDIR [BUILD_DIR]
# Writes OUTDIR/run.lcmlog and OUTDIR/bus.key; exit 0, or 70 when a step fails.
set -euo pipefail
out="${1:?usage: record-episode.sh OUTDIR [BUILD_DIR]}"
here="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${2:-$here/build}/bin"
url='udpm://239.255.76.67:7667?ttl=0'
mkdir -p "$out"
rm -f "$out/bus.key"
"$bin/memtirl-bus-key" "$out/bus.key"
export MEMTIRL_KEY_FILE="$out/bus.key" LCM_DEFAULT_URL="$url"
pids=()
cleanup() { for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
lcm-logger --lcm-url="$url" --force --quiet "$out/run.lcmlog" & pids+=($!)
"$bin/memtirl-sim" --lcm-url "$url" --speed 4 --seed 1 >"$out/sim.log" 2>&1 & pids+=($!)
"$bin/memtirl-solve" --experts "$here/config/experts.ini" --model-out "$out/experts.model" >"$out/solve.log" 2>&1 || exit 70
"$bin/memtirl-lcm-wait" --lcm-url "$url" --timeout 20 SIM_STATUS >/dev/null || exit 70
"$bin/memtirl-executor" --lcm-url "$url" --mode expert --model "$out/experts.model" \
  --experts "$here/config/experts.ini" --episodes 2 --seed 1000 --sim-speed 4 >"$out/executor.log" 2>&1 || exit 70
echo "record-episode: wrote $out/run.lcmlog (key $out/bus.key)"
