#!/usr/bin/env bash
# memtirl-bus-relay copies only authentic, well-formed messages, each once,
# with their original signature (the far side verifies them): an unsigned
# message, one signed with another key, a signed payload of no known type and
# replays of a signed message are not copied; one signed message is, and its
# RELAY_STATUS counts the refusals. One host, two ttl=0 buses.
#   relay_signed_only.sh BUILD_DIR PORT   (uses PORT and PORT+1)
set -euo pipefail
bin="$1/bin"
port=$2
cell="udpm://239.255.76.67:$port?ttl=0"
fleet="udpm://239.255.76.67:$((port + 1))?ttl=0"
tmp=$(mktemp -d)
relay_pid=""
cleanup() {
    [ -z "$relay_pid" ] || { kill "$relay_pid" 2> /dev/null || true; wait "$relay_pid" 2> /dev/null || true; }
    rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "relay_signed_only: $*" >&2; [ ! -f "$tmp/relay.log" ] || cat "$tmp/relay.log" >&2; exit 1; }

"$bin/memtirl-bus-key" "$tmp/other.key" > /dev/null
head -c 16 /dev/zero > "$tmp/zeros"
"$bin/memtirl-bus-relay" --cell "$cell" --fleet "$fleet" --name t --up LEARN_REQUEST > "$tmp/relay.log" 2>&1 &
relay_pid=$!
"$bin/memtirl-lcm-wait" --lcm-url "$fleet" --timeout 10 RELAY_STATUS || fail "no RELAY_STATUS on the fleet bus"

# expect_copies N CMD...: while CMD publishes on the cell bus, N messages (0: none) arrive on the fleet bus.
expect_copies() {
    local n=$1; shift
    local want=$((n > 0 ? n : 1)) rc=0
    "$bin/memtirl-lcm-wait" --lcm-url "$fleet" --timeout 2 --count "$want" LEARN_REQUEST 2> /dev/null &
    local w=$!
    sleep 0.3
    LCM_DEFAULT_URL="$cell" "$@" > /dev/null
    wait "$w" || rc=$?
    if [ "$n" = 0 ]; then [ "$rc" = 75 ] || fail "copied: $*"
    else [ "$rc" = 0 ] || fail "fewer than $n copies: $*"; fi
}
expect_copies 0 "$bin/bus-forge" unsigned LEARN_REQUEST learn
expect_copies 0 "$bin/bus-forge" "key:$tmp/other.key" LEARN_REQUEST learn
expect_copies 0 "$bin/bus-forge" "key:$MEMTIRL_KEY_FILE" LEARN_REQUEST "file:$tmp/zeros"
expect_copies 1 "$bin/bus-forge" "key:$MEMTIRL_KEY_FILE" LEARN_REQUEST learn
# Three identical signed copies (two replays): exactly one crosses.
expect_copies 1 "$bin/bus-forge" "key:$MEMTIRL_KEY_FILE" LEARN_REQUEST learn 3
"$bin/memtirl-lcm-wait" --lcm-url "$fleet" --timeout 2 --count 2 LEARN_REQUEST 2> /dev/null &
w=$!
sleep 0.3
LCM_DEFAULT_URL="$cell" "$bin/bus-forge" "key:$MEMTIRL_KEY_FILE" LEARN_REQUEST learn 3 > /dev/null
rc=0; wait "$w" || rc=$?
[ "$rc" = 75 ] || fail "a replayed message was copied"
kill "$relay_pid"; wait "$relay_pid" || true; relay_pid=""
grep -q "t: forwarded 3 up, 0 down" "$tmp/relay.log" || fail "expected 3 messages forwarded up"
echo "relay_signed_only: unsigned, wrongly signed, typeless and replayed messages stay; signed ones cross once"
