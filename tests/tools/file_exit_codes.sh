#!/usr/bin/env bash
# One meaning per situation across binaries (README.md "Exit codes"): a
# missing input file is 66 everywhere, a malformed data file 65, an invalid
# configuration file 78, an output that cannot be created 73.
# usage: file_exit_codes.sh BUILD PORT
set -u
build="$1"; port="$2"
bin="$build/bin"
export LCM_DEFAULT_URL="udpm://239.255.76.67:${port}?ttl=0"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
printf 'not json {' >"$work/bad.json"
printf 'garbage bytes, not a learned_model_t' >"$work/bad.model"
mkdir -p "$work/bad-store"
printf 'garbage garbage garbage garbage' >"$work/bad-store/store.log"
printf '[expert]\nweights = 0.1, zero, 0.2\n' >"$work/bad.ini"

# expect CODE COMMAND...
expect() {
  local want="$1"; shift
  local rc=0
  timeout 20 "$@" >"$work/out" 2>"$work/err" </dev/null || rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $* exited $rc, expected $want"; sed 's/^/    /' "$work/err" | tail -3
    failures=$((failures + 1))
  else
    echo "ok $want: $(basename "$1"): $(head -1 "$work/err")"
  fi
}

expect 66 "$bin/memtirl-solve" --mdp "$work/missing.json" --theta 1
expect 65 "$bin/memtirl-solve" --mdp "$work/bad.json" --theta 1
expect 66 "$bin/memtirl-solve" --experts "$work/missing.ini" --model-out "$work/x.model"
expect 78 "$bin/memtirl-solve" --experts "$work/bad.ini" --model-out "$work/x.model"
expect 73 "$bin/memtirl-solve" --experts default --model-out "$work/no/such/dir/x.model"
expect 73 "$bin/memtirl-solve" --export-mdp "$work/no/such/dir/onion.json"
expect 66 "$bin/memtirl-executor" --model "$work/missing.model"
expect 65 "$bin/memtirl-executor" --model "$work/bad.model"
"$bin/memtirl-solve" --experts default --model-out "$work/good.model" 2>/dev/null ||
  { echo "FAIL: memtirl-solve could not write the experts' model"; exit 1; }
expect 66 "$bin/memtirl-executor" --model "$work/good.model" --experts "$work/missing.ini"
expect 78 "$bin/memtirl-executor" --model "$work/good.model" --experts "$work/bad.ini"
expect 66 "$bin/memtirl-sort-table" --csv "$work/t.csv" --label x --count-from-model "$work/missing.model"
expect 65 "$bin/memtirl-sort-table" --csv "$work/t.csv" --label x --count-from-model "$work/bad.model"
expect 73 "$bin/memtirl-sort-table" --csv "$work/no/such/dir/t.csv" --label x
# One size limit for every model file (memtirl/msg_file.h): the largest valid
# learned_model_t, 387,971 bytes. The experts' model padded past it is refused
# by both readers, with the limit in the message.
cp "$work/good.model" "$work/big.model" && truncate -s 387972 "$work/big.model"
for cmd in "memtirl-executor --model" "memtirl-sort-table --csv $work/t.csv --label x --count-from-model"; do
  # shellcheck disable=SC2086
  expect 65 "$bin/"$cmd "$work/big.model"
  grep -q "387971 bytes" "$work/err" || { echo "FAIL: ${cmd%% *} did not name the model size limit"; failures=$((failures + 1)); }
done
expect 65 "$bin/memtirl-learner" --store "$work/bad-store"
expect 74 "$bin/memtirl-learner" --store /proc/self/no-such-dir
expect 66 "$bin/memtirl-learner" --experts "$work/missing.ini"
expect 78 "$bin/memtirl-learner" --experts "$work/bad.ini"
if [ -x "$bin/memtirl-experiment" ]; then
  expect 66 "$bin/memtirl-experiment" --experts "$work/missing.ini" --out "$work/exp" --no-plot
  expect 78 "$bin/memtirl-experiment" --experts "$work/bad.ini" --out "$work/exp" --no-plot
fi

[ "$failures" -eq 0 ] || { echo "FAIL: $failures case(s)"; exit 1; }
echo PASS
