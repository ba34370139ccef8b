#!/usr/bin/env bash
# tools/lcm-spy.sh and tools/lcm-logplayer-gui.sh: without a display each says
# so in one line and exits 69 (no Java stack trace); with one (Xvfb) the log
# player plays a recorded memtirl log.
set -euo pipefail
src="$1"; build="$2"; port="$3"
url="udpm://239.255.76.67:${port}?ttl=0"
tmp=$(mktemp -d)
pid=""; sim=""; logger=""
cleanup() {
  [ -z "$pid" ] || kill -TERM -- "-$pid" 2>/dev/null || true
  for p in $sim $logger; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# A short log with the simulator's messages in it.
lcm-logger --lcm-url="$url" --quiet "$tmp/run.lcmlog" >/dev/null 2>&1 &
logger=$!
"$build/bin/memtirl-sim" --lcm-url "$url" --lockstep >"$tmp/sim.log" 2>&1 </dev/null &
sim=$!
"$build/bin/memtirl-lcm-wait" --lcm-url "$url" --timeout 20 --count 2 SIM_STATUS >/dev/null
kill -INT "$sim" "$logger"; wait "$sim" "$logger" || true
sim=""; logger=""
[ -s "$tmp/run.lcmlog" ] || fail "no log recorded"

for tool in lcm-spy.sh "lcm-logplayer-gui.sh $tmp/run.lcmlog"; do
  rc=0
  # shellcheck disable=SC2086
  env -u DISPLAY bash "$src/tools/"$tool --build "$build" --lcm-url "$url" >"$tmp/out" 2>&1 || rc=$?
  [ "$rc" -eq 69 ] || { cat "$tmp/out"; fail "$tool without a display exited $rc, expected 69"; }
  [ "$(wc -l <"$tmp/out")" -eq 1 ] || { cat "$tmp/out"; fail "$tool: not one line"; }
  grep -q "no display" "$tmp/out" || fail "$tool: does not say there is no display"
  ! grep -q "Exception" "$tmp/out" || fail "$tool: Java stack trace"
done

setsid xvfb-run -a bash "$src/tools/lcm-logplayer-gui.sh" --build "$build" --lcm-url "$url" \
  "$tmp/run.lcmlog" >"$tmp/player" 2>&1 &
pid=$!
for _ in $(seq 1 100); do
  grep -q "^Total seconds:" "$tmp/player" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.2
done
grep -q "^Total seconds:" "$tmp/player" || { cat "$tmp/player"; fail "the log player did not open the log"; }
echo "OK: both wrappers refuse to start without a display; the log player opens a memtirl log"
