#!/usr/bin/env bash
# Every binary refuses a numeric option value it cannot take exactly as
# written (fraction for an integer, exponent, trailing junk, sign on an
# unsigned, NaN, out of range) with exit 64 (README.md "Exit codes") and a
# message that names the option and the value, instead of running with a
# truncated or wrapped number.
# usage: bad_numeric_options.sh SRC BUILD PORT
set -u
src="$1"; build="$2"; port="$3"
bin="$build/bin"
url="udpm://239.255.76.67:${port}?ttl=0"
export LCM_DEFAULT_URL="$url"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

# check OPTION VALUE COMMAND...: COMMAND must exit 64 and name OPTION and VALUE on stderr.
check() {
  local opt="$1" value="$2"; shift 2
  local rc=0
  timeout 20 "$@" >"$work/out" 2>"$work/err" </dev/null || rc=$?
  if [ "$rc" -ne 64 ]; then
    echo "FAIL: $* exited $rc, expected 64"; sed 's/^/    /' "$work/err" | head -5
    failures=$((failures + 1)); return
  fi
  if ! grep -qF -- "$opt" "$work/err" || ! grep -qF -- "'$value'" "$work/err"; then
    echo "FAIL: $* did not name $opt and '$value':"; sed 's/^/    /' "$work/err" | head -5
    failures=$((failures + 1)); return
  fi
  echo "ok: $(basename "$1") ${*:2} -> 64: $(head -1 "$work/err")"
}

# The cases measured on the old main (issue 13): each ran with another number.
check --seed 2.5e3 "$bin/memtirl-sim" --seed 2.5e3
check --seed 1e30 "$bin/memtirl-sim" --seed 1e30
check --onions 2.5 "$bin/memtirl-sim" --onions 2.5
check --seed -1 "$bin/memtirl-executor" --seed -1
# One or more per binary.
check --speed nan "$bin/memtirl-sim" --speed nan
check --batches 0x10 "$bin/memtirl-sim" --batches 0x10
check --step 0.5 "$bin/memtirl-sim" --step 0.5
check --steps 50x "$bin/memtirl-executor" --steps 50x
check --result-timeout 1e300 "$bin/memtirl-executor" --result-timeout 1e300
check --max-failures " 5" "$bin/memtirl-executor" --max-failures " 5"
check --follow 2x "$bin/memtirl-executor" --mode evaluate --follow 2x
check --follow 0 "$bin/memtirl-executor" --mode evaluate --follow=0
check --steps 2.5 "$bin/memtirl-learner" --steps 2.5
check --max-demos 99999999999999999999 "$bin/memtirl-learner" --max-demos 99999999999999999999
check --status-hz inf "$bin/memtirl-learner" --status-hz inf
check --seed 1.5 "$bin/memtirl" learn --method memtirl --seed 1.5
check --max-clusters 17 "$bin/memtirl" learn --method memtirl --max-clusters 17
check --timeout 0 "$bin/memtirl" learn --method memtirl --timeout 0
check --window "" "$bin/memtirl" status --window ""
check --steps 1e3 "$bin/memtirl-solve" --onion --theta 1,0,0,0,0,0,0,0 --steps 1e3
check --discount 1.5 "$bin/memtirl-solve" --onion --theta 1,0,0,0,0,0,0,0 --discount 1.5
check "--theta item 2" "0x1p3" "$bin/memtirl-solve" --onion --theta 1,0x1p3,0,0,0,0,0,0
if [ -x "$bin/memtirl-experiment" ]; then
  check --seeds 2.5 "$bin/memtirl-experiment" --seeds 2.5 --out "$work/exp"
  check --param "1e400" "$bin/memtirl-experiment" --param memtirl:lr=1e400 --out "$work/exp"
fi
check --count -1 "$bin/memtirl-sort-table" --csv "$work/t.csv" --label x --count -1
check --seed 7.0 "$bin/memtirl-sort-table" --csv "$work/t.csv" --label x --seed 7.0
check --timeout 5s "$bin/memtirl-lcm-wait" --timeout 5s LEARNER_STATUS
check --count 0 "$bin/memtirl-lcm-wait" --count 0 LEARNER_STATUS
check --count 2.5 "$bin/memtirl-octomap-save" --output "$work/m.bt" --count 2.5
check --timeout -1 "$bin/memtirl-octomap-save" --output "$work/m.bt" --timeout -1
check --episodes 2.5 bash "$src/tools/launch.sh" --no-build --build "$build" --episodes 2.5

# Options without a numeric value share the code: an unknown option is 64 too.
for exe in memtirl-sim memtirl-executor memtirl-learner memtirl-solve memtirl-sort-table \
           memtirl-lcm-wait memtirl-octomap-save; do
  rc=0
  timeout 20 "$bin/$exe" --no-such-option >/dev/null 2>&1 </dev/null || rc=$?
  [ "$rc" -eq 64 ] || { echo "FAIL: $exe --no-such-option exited $rc, expected 64"; failures=$((failures + 1)); }
done

[ "$failures" -eq 0 ] || { echo "FAIL: $failures case(s)"; exit 1; }
echo PASS
