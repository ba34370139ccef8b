#!/usr/bin/env bash
# 1000 malformed messages interleaved with 100 valid ones: the daemon stays
# alive, every rejection counter matches what was sent, all 100 valid
# demonstrations are stored (and still there after a restart).
source "$(dirname "$0")/common.sh"

start_daemon daemon
"$TOOL" garbage --url "$URL" --valid 100 --invalid 1000 --experts "$EXPERTS" --seed 9 --timeout 15 \
  || fail "the counters do not add up"
kill -0 "$DAEMON_PID" || fail "the daemon died"
grep -q "dropped .* message(s) since the last report" "$WORK/daemon.log" || fail "no rate-limited rejection log line"
lines=$(grep -c "dropped .* message(s)" "$WORK/daemon.log")
[ "$lines" -le 20 ] || fail "rejection logging is not rate-limited ($lines lines)"
stop_daemon

start_daemon daemon2
"$TOOL" wait-status --url "$URL" --held 100 --timeout 5 || fail "after a restart the 100 valid demonstrations are not all there"
stop_daemon
echo PASS
