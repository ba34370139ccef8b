#!/usr/bin/env bash
# Two work cells and a learner in three network namespaces (tools/fleet.sh):
# each cell demonstrates a different expert on its own bus, its relay copies
# the demonstrations to the fleet bus (ttl=1 over a bridge), and the learner
# learns one model that holds both behaviours, each cell's demonstrations
# assigned to one of them. Also: the relay refuses a channel copied both
# ways and a fleet ttl above 0 without --multi-host. Exits 77 (skipped) where
# network namespaces cannot be made.
#   fleet_two_cells.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
bin="$build/bin"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "fleet_two_cells: $*" >&2; exit 1; }

relay() { "$bin/memtirl-bus-relay" --key-file "$MEMTIRL_KEY_FILE" "$@" > /dev/null 2> "$tmp/err"; }
set +e
relay --cell 'udpm://239.255.76.67:7801?ttl=0' --fleet 'udpm://239.255.76.68:7802?ttl=1' --name c \
    --up DEMONSTRATION --multi-host --down DEMONSTRATION
rc_loop=$?
relay --cell 'udpm://239.255.76.67:7801?ttl=0' --fleet 'udpm://239.255.76.68:7802?ttl=1' --name c \
    --up DEMONSTRATION
rc_ttl=$?
set -e
[ "$rc_loop" = 64 ] || fail "a channel copied both ways: exit $rc_loop, expected 64"
[ "$rc_ttl" = 64 ] || fail "fleet ttl=1 without --multi-host: exit $rc_ttl, expected 64"

set +e
bash "$src/tools/fleet.sh" --build "$build" --cells 2 --episodes 3 --steps 25 --no-evaluate --out "$tmp/run" > "$tmp/out" 2>&1
rc=$?
set -e
if [ "$rc" = 69 ]; then
    echo "SKIP: $(tail -1 "$tmp/out")"
    exit 77
fi
cat "$tmp/out"
[ "$rc" = 0 ] || fail "tools/fleet.sh exited $rc"
grep -q 'cells published 6 demonstrations.*the learner holds 6$' "$tmp/out" \
    || fail "the learner does not hold the 6 demonstrations the two cells published"
grep -q 'one model, 2 learned behaviour(s)' "$tmp/out" || fail "the model does not have 2 behaviours"
# Each cell's 3 demonstrations in one behaviour, the two cells in different ones.
c1=$(awk -F'|' '$2 ~ /cell1/ { for (i = 5; i < NF; i++) if ($i + 0 == 3) print i }' "$tmp/run/fleet.txt")
c2=$(awk -F'|' '$2 ~ /cell2/ { for (i = 5; i < NF; i++) if ($i + 0 == 3) print i }' "$tmp/run/fleet.txt")
[ -n "$c1" ] && [ -n "$c2" ] && [ "$c1" != "$c2" ] \
    || fail "the cells' demonstrations are not one behaviour per cell: $(cat "$tmp/run/fleet.txt")"
# The relays forwarded (their final line), and no namespace of the run is left.
for k in 1 2; do
    grep -q "cell$k: forwarded [1-9][0-9]* up" "$tmp/run/logs/relay$k.log" || fail "relay $k forwarded nothing up"
done
! ip netns list | grep -q '^mtf' || fail "namespaces left behind: $(ip netns list)"
echo "fleet_two_cells: one model with both behaviours from two cells in two namespaces"
