#!/usr/bin/env bash
# lcm-spy, started through the project's wrapper under Xvfb, must find every
# memtirl message type (one per lcmtypes/*.lcm file).
set -euo pipefail
src="$1"; build="$2"; port="$3"
expected=$(ls "$src"/lcmtypes/*.lcm | wc -l)
out=$(mktemp)
trap 'rm -f "$out"' EXIT
# lcm-spy runs until closed: wait for its type scan (at most 20 s), then stop it.
setsid xvfb-run -a "$src/tools/lcm-spy.sh" --build "$build" \
  --lcm-url "udpm://239.255.76.67:${port}?ttl=0" >"$out" 2>&1 &
pid=$!
for _ in $(seq 1 100); do
  grep -q "^Found [0-9]* plugins" "$out" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.2
done
kill -TERM -- "-$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
cat "$out"
found=$(sed -n 's/^Found \([0-9]*\) LCM types.*/\1/p' "$out" | head -1)
if [ "$found" != "$expected" ]; then
  echo "FAIL: lcm-spy found '${found:-none}' LCM types, expected $expected" >&2
  exit 1
fi
echo "OK: lcm-spy found all $expected memtirl types"
