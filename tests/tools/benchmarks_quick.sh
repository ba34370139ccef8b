#!/usr/bin/env bash
# The reduced docs/benchmarks.md: tools/benchmarks.sh --quick end to end
# (every problem and method, small instances), then the shape of every table
# and values that must hold: on the onion's default start ME-MTIRL recovers
# both behaviours (ARI 1, EVD 0, 2 clusters), single-task MaxEnt has one
# cluster (ARI 0) everywhere, no run failed, metrics in their ranges.
set -euo pipefail
SRC="$1"
BUILD="$2"
W="$(mktemp -d "${TMPDIR:-/tmp}/memtirl-bench-quick.XXXXXX")"
trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$SRC"

rc=0
tools/benchmarks.sh --bogus >/dev/null 2>&1 || rc=$?
[ "$rc" -eq 64 ] || fail "unknown option: expected exit 64, got $rc"

tools/benchmarks.sh --quick --build "$BUILD" --work "$W/work" --doc "$W/doc.md" >"$W/out.txt" 2>&1 \
  || { cat "$W/out.txt"; fail "tools/benchmarks.sh --quick failed"; }
doc="$W/doc.md"
[ -s "$doc" ] || fail "no document"
! grep -q '@@' "$doc" || fail "unfilled marker in the document"
[ "$(grep -c '^| method | N | runs | EVD | matched ILE | ARI | F-score | K right | clusters | CPU s |$' "$doc")" -eq 7 ] \
  || fail "expected 7 tables"
grep -q '^| \*\*total\*\* |' "$doc" || fail "no cost table"

# Rows per suite: maxent, memtirl, EM-MLIRL with K known, DPM-BIRL, and EM-MLIRL
# with K = 2 where K is not 2; one N each in quick mode.
for s in onion-default:4 onion-uniform:4 onion-eps:4 objectworld:4 gridworld:5 garnet:5 highway:5; do
  name="${s%%:*}" rows="${s##*:}"
  t="$W/work/$name/table.tsv"
  [ "$(wc -l <"$t")" -eq "$rows" ] || fail "$name: $(wc -l <"$t") rows, expected $rows"
  [ "$(grep -c "^|" "$W/work/$name/table.md")" -eq $((rows + 2)) ] || fail "$name: Markdown table has the wrong size"
  grep -q "^build\|memtirl-experiment" "$W/work/$name/commands.txt" || fail "$name: no command recorded"
  # label N runs failed evd mile ari fscore right clusters cpu
  awk -F'\t' -v n="$name" '
    $4 != 0 { print n ": " $1 " has failed runs"; bad = 1 }
    !($5 >= 0) || !($6 >= 0) { print n ": " $1 " EVD or matched ILE not >= 0"; bad = 1 }
    !($7 <= 1 && $7 >= -1) || !($8 >= 0 && $8 <= 1) { print n ": " $1 " ARI or F-score out of range"; bad = 1 }
    !($11 > 0) { print n ": " $1 " no CPU time"; bad = 1 }
    $1 == "maxent" && ($10 != 1 || $7 != 0) { print n ": maxent with " $10 " clusters, ARI " $7; bad = 1 }
    END { exit bad }' "$t" || fail "$name: bad values"
done
awk -F'\t' '$1 == "memtirl" { found = 1; if ($7 != 1 || $5 != 0 || $10 != 2 || $9 != $3) exit 1 }
  END { exit !found }' "$W/work/onion-default/table.tsv" \
  || fail "memtirl on the onion's default start: $(grep memtirl "$W/work/onion-default/table.tsv")"

# Refilling the template from the same CSVs gives the same document.
cp "$doc" "$W/first.md"
tools/benchmarks.sh --quick --reuse --build "$BUILD" --work "$W/work" --doc "$doc" >/dev/null
cmp -s "$doc" "$W/first.md" || fail "--reuse changed the document"
echo PASS
