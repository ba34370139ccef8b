#!/usr/bin/env bash
# A cell's link to the learner goes down mid-run and comes back
# (tools/fleet.sh --cut): the cell keeps running on its own bus, the run
# finishes, one model is learned, the other cell loses nothing, and the cut
# cell's gap (published - held) is reported; everything the learner counted
# is in the model. Exits 77 (skipped) where network namespaces cannot be made.
#   fleet_link_cut.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "fleet_link_cut: $*" >&2; exit 1; }
set +e
bash "$src/tools/fleet.sh" --build "$build" --cells 2 --episodes 3 --steps 25 --no-evaluate --cut 2:2:12 \
    --out "$tmp/run" > "$tmp/out" 2>&1
rc=$?
set -e
if [ "$rc" = 69 ]; then
    echo "SKIP: $(tail -1 "$tmp/out")"
    exit 77
fi
cat "$tmp/out"
[ "$rc" = 0 ] || fail "tools/fleet.sh exited $rc"
grep -q 'cell 2: link down' "$tmp/out" && grep -q 'cell 2: link up' "$tmp/out" || fail "the link was not cut and restored"
# | cellK | published | held (gap) | ...
row() { awk -F'|' -v c="cell$1" '$2 ~ c { gsub(/[()]/, "", $4); split($4, h, " "); print $3 + 0, h[1], h[2] }' "$tmp/run/fleet.txt"; }
read -r p1 h1 g1 <<< "$(row 1)"
read -r p2 h2 g2 <<< "$(row 2)"
[ "$p1" = 3 ] && [ "$h1" = 3 ] && [ "$g1" = 0 ] || fail "cell 1 (never cut) lost demonstrations: $(row 1)"
[ "$p2" = 3 ] || fail "cell 2 did not finish its 3 demonstrations: $(row 2)"
[ "$h2" -le "$p2" ] && [ "$g2" = $((p2 - h2)) ] || fail "cell 2's gap is wrong: $(row 2)"
held=$(sed -n 's/.*the learner holds \([0-9]*\)$/\1/p' "$tmp/out")
[ "$held" = $((h1 + h2)) ] || fail "the learner counted $held, the model holds $((h1 + h2))"
echo "fleet_link_cut: cell 2 cut for 12 s: published $p2, held $h2 (gap $g2); cell 1 lost nothing"
