#!/bin/sh
# ctest memtirl_experiment_shard: a sweep run as 3 shards and merged gives the
# bytes of the unsharded run apart from the timing columns (ile.csv seconds;
# ile_detail.csv seconds and cpu_seconds; the summary's seconds column and
# wall time), and bad shard arguments and incomplete or mixed partials are
# refused with their documented exit codes.
#   shard_test.sh PATH/TO/memtirl-experiment
set -eu
exp=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail() { echo "shard_test: $*" >&2; exit 1; }
sweep="--methods memtirl,maxent,emmlirl --n 2,4 --seeds 2 --steps 20 --no-plot"

# shellcheck disable=SC2086
"$exp" $sweep --out "$d/full" > /dev/null 2>&1 || fail "unsharded run failed"
for i in 0 1 2; do
    # shellcheck disable=SC2086
    "$exp" $sweep --shard "$i/3" --threads 1 --out "$d/p$i" > /dev/null 2>&1 || fail "shard $i/3 failed"
    test -s "$d/p$i/partial.txt" || fail "shard $i wrote no partial"
    test ! -e "$d/p$i/ile.csv" || fail "a shard wrote ile.csv"
done
# Any order, files or folders.
"$exp" --merge --out "$d/merged" "$d/p2" "$d/p0/partial.txt" "$d/p1" > /dev/null 2>&1 || fail "merge failed"

strip_csv() { # FILE COLUMNS...: the file without the given comma-separated columns
    f=$1; shift
    awk -F, -v cols="$*" 'BEGIN { n = split(cols, c, " "); for (i = 1; i <= n; i++) drop[c[i]] = 1 }
        { out = ""; for (i = 1; i <= NF; i++) if (!(i in drop)) out = out $i ","; print out }' "$f"
}
strip_summary() { # the seconds column (16th word) and the wall time of the last line
    awk '/wall time/ { sub(/; wall time.*/, ""); print; next } { $16 = ""; print }' "$1"
}
for which in full merged; do
    strip_csv "$d/$which/ile.csv" 8 > "$d/$which.ile"
    strip_csv "$d/$which/ile_detail.csv" 12 22 > "$d/$which.detail"
    strip_summary "$d/$which/summary.txt" > "$d/$which.summary"
done
test "$(wc -l < "$d/full.ile")" -eq 13 || fail "expected 12 runs in ile.csv"
for f in ile detail summary; do
    cmp "$d/full.$f" "$d/merged.$f" || fail "merged $f differs from the unsharded run"
done
for f in ile.dat ile.gp evd.dat evd.gp; do
    cmp "$d/full/$f" "$d/merged/$f" || fail "merged $f differs from the unsharded run"
done

expect() { # CODE WHAT COMMAND...
    code=$1 what=$2; shift 2
    set +e
    "$@" > /dev/null 2> "$d/err"
    rc=$?
    set -e
    [ "$rc" = "$code" ] || { cat "$d/err" >&2; fail "$what: exit $rc, expected $code"; }
}
for bad in 3/3 -1/3 1/0 1 a/3 1/3/4 "1/ 3" 0/3x; do
    expect 64 "--shard $bad" "$exp" --shard "$bad" --out "$d/x"
    grep -q -- "--shard needs I/N" "$d/err" || fail "--shard $bad: no clear message"
done
expect 65 "a missing shard" "$exp" --merge --out "$d/m" "$d/p0" "$d/p2"
grep -q "missing shard(s) 1/3" "$d/err" || fail "the missing shard is not named"
expect 65 "a repeated shard" "$exp" --merge --out "$d/m" "$d/p0" "$d/p1" "$d/p1" "$d/p2"
# shellcheck disable=SC2086
"$exp" $sweep --seeds 3 --shard 1/3 --out "$d/q1" > /dev/null 2>&1 || fail "shard of another sweep failed"
expect 65 "a shard of another sweep" "$exp" --merge --out "$d/m" "$d/p0" "$d/q1" "$d/p2"
grep -q "another sweep" "$d/err" || fail "a foreign shard is not reported as such"
head -n 10 "$d/p1/partial.txt" > "$d/cut.txt"
expect 65 "a truncated partial" "$exp" --merge --out "$d/m" "$d/p0" "$d/cut.txt" "$d/p2"
grep -q "cut.txt:10: truncated" "$d/err" || fail "a truncated partial is not named with its line"
expect 66 "an unreadable partial" "$exp" --merge --out "$d/m" "$d/nonexistent"
expect 64 "--merge with sweep options" "$exp" --merge --seeds 2 --out "$d/m" "$d/p0"
expect 64 "--merge without partials" "$exp" --merge --out "$d/m"
echo "shard_test: 3 shards merged = unsharded (12 runs); bad shards and partials refused"
