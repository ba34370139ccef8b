#!/usr/bin/env bash
# tools/launch.sh leaves no process of its run behind, whichever way it ends,
# and says why it ended:
#   exit_paths.sh SOURCE_DIR BUILD_DIR PORT PATH
# PATH: done (a short run to its end), keep (--keep: the processes stay for
# memtirl status, which shows the model just learned, until Ctrl-C), int (Ctrl-C: SIGINT to its process group), term, hup (to the script
# alone), failed-step (the evaluating executor fails while a table recorder
# runs), crashed-daemon (the simulator is killed), busy-port (another memtirl
# system is talking on the port), bad-experts, usage.
set -euo pipefail
set -m  # job control: the run gets its own process group and may trap SIGINT
src="$1"; build="$2"; port="$3"; path="$4"
tmp=$(mktemp -d)
out="$tmp/run"
others=()
launch=""
cleanup() {
  local p
  # A failed check may leave the run going (--keep): stop it like Ctrl-C.
  [ -z "$launch" ] || kill -INT -- "-$launch" 2>/dev/null || true
  for p in "${others[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL ($path): $*" >&2; [ -f "$tmp/launch.out" ] && sed 's/^/  | /' "$tmp/launch.out" >&2; exit 1; }

# Processes of the run: everything launch.sh starts carries the run's bus key
# in its environment or the run's (unique) folder on its command line. (Not
# the port: /proc also shows other network namespaces' processes.)
leftovers() {
  local d pid
  for d in /proc/[0-9]*; do
    pid=${d#/proc/}
    [ "$pid" = "$$" ] && continue
    case " ${others[*]} " in *" $pid "*) continue ;; esac
    { if tr '\0' '\n' <"$d/environ" | grep -qxF "MEMTIRL_KEY_FILE=$out/bus.key" ||
         tr '\0' ' ' <"$d/cmdline" | grep -qF "$out"; then
        echo "$pid $(tr '\0' ' ' <"$d/cmdline")"
      fi; } 2>/dev/null || true
  done
}

start() {  # launch.sh options...
  bash "$src/tools/launch.sh" --no-build --build "$build" --out "$out" --port "$port" "$@" \
    >"$tmp/launch.out" 2>&1 &
  launch=$!
}
wait_for() {  # pattern, seconds
  local i
  for (( i = 0; i < $2 * 10; i++ )); do
    grep -qE -e "$1" "$tmp/launch.out" 2>/dev/null && return 0
    kill -0 "$launch" 2>/dev/null || break
    sleep 0.1
  done
  fail "'$1' not printed within $2 s"
}
ended() {  # expected exit status
  local rc=0 t0=$SECONDS
  wait "$launch" || rc=$?
  [ "$rc" -eq "$1" ] || fail "launch exited $rc, expected $1"
  local left
  left=$(leftovers)
  [ -z "$left" ] || fail "processes of the run left behind: $left"
}

bin="$build/bin"
case "$path" in
  done)
    start --episodes 4 --seeds 1 --batches 1
    ended 0
    grep -q "sorting outcomes" "$tmp/launch.out" || fail "no table printed"
    ;;
  keep)
    start --episodes 4 --seeds 1 --batches 1 --keep
    wait_for "--keep: processes still running" 180
    "$bin/memtirl" status --key-file "$out/bus.key" --lcm-url "udpm://239.255.76.67:$port?ttl=0" \
      --window 1.5 >"$tmp/status" || fail "memtirl status failed"
    n=$(sed -n 's/^model [0-9]* (method memtirl.*, \([0-9]*\) behaviours\{0,1\},.*/\1/p' "$out/logs/learn-memtirl.log")
    obj=$(sed -n 's/^model [0-9]* (method memtirl.* objective \(.*\)$/\1/p' "$out/logs/learn-memtirl.log")
    [ -n "$n" ] && [ -n "$obj" ] || fail "no model line in the learn log"
    line=$(grep '^LEARNER_STATUS' "$tmp/status") || fail "status did not hear the learner"
    case "$line" in *" obj $obj "*" clusters $n "*) ;;
      *) fail "status shows '$line', the model had $n behaviours, objective $obj" ;; esac
    kill -INT -- "-$launch"; ended 130
    ;;
  int|term|hup)
    start --episodes 200
    wait_for "expert demonstrates" 60
    sleep 1
    case "$path" in
      int) kill -INT -- "-$launch"; ended 130 ;;
      term) kill -TERM "$launch"; ended 143 ;;
      hup) kill -HUP "$launch"; ended 129 ;;
    esac
    grep -q "interrupted by SIG${path^^}" "$tmp/launch.out" || fail "no 'interrupted' message"
    ;;
  failed-step)
    # The same binaries, but the evaluating executor fails after a moment.
    mkdir -p "$tmp/build/bin"
    for f in "$bin"/*; do ln -s "$f" "$tmp/build/bin/"; done
    rm "$tmp/build/bin/memtirl-executor"
    cat >"$tmp/build/bin/memtirl-executor" <<SH
#!/bin/sh
case "\$*" in *"--mode evaluate"*)
  sleep 1; echo "memtirl-executor: error: injected failure for the test" >&2; exit 4 ;;
esac
exec "$bin/memtirl-executor" "\$@"
SH
    chmod +x "$tmp/build/bin/memtirl-executor"
    bash "$src/tools/launch.sh" --no-build --build "$tmp/build" --out "$out" --port "$port" \
      --episodes 4 --seeds 1 --batches 1 >"$tmp/launch.out" 2>&1 &
    launch=$!
    ended 79
    grep -q "step 'evaluate-Expert-1' failed: it exited with 4" "$tmp/launch.out" || fail "failure not reported"
    grep -q "injected failure" "$tmp/launch.out" || fail "the log's error line is not shown"
    ;;
  crashed-daemon)
    start --episodes 200
    wait_for "expert demonstrates" 60
    pid=$(leftovers | awk '/memtirl-sim /{ print $1; exit }')
    [ -n "$pid" ] || fail "simulator not found"
    kill -KILL "$pid"
    ended 79
    grep -q "process 'sim' (pid $pid) was killed by signal 9 (KILL)" "$tmp/launch.out" || fail "crash not reported"
    ;;
  busy-port)
    "$bin/memtirl-bus-key" "$tmp/other.key"
    "$bin/memtirl-sim" --key-file "$tmp/other.key" --lcm-url "udpm://239.255.76.67:$port?ttl=0" \
      >"$tmp/other.log" 2>&1 </dev/null &
    others+=($!)
    "$bin/memtirl-lcm-wait" --key-file "$tmp/other.key" --lcm-url "udpm://239.255.76.67:$port?ttl=0" \
      --timeout 20 SIM_STATUS >/dev/null
    start
    ended 69
    grep -q "another memtirl system is talking on port $port" "$tmp/launch.out" || fail "no clear message"
    [ ! -e "$out/logs/sim.log" ] || fail "a simulator was started anyway"
    ;;
  bad-experts)
    printf '[behaviour pick]\nweights = 1, 2, oops\n' >"$tmp/bad.ini"
    t0=$SECONDS
    start --experts "$tmp/bad.ini"
    ended 78
    [ $(( SECONDS - t0 )) -le 10 ] || fail "took $(( SECONDS - t0 )) s to refuse the file"
    grep -q "is not a valid behaviours file" "$tmp/launch.out" || fail "no clear message"
    grep -q "bad.ini" "$tmp/launch.out" || fail "the message does not name the file"
    ;;
  usage)
    for args in "--seed 2" "--episodes" "--episodes --seeds 1" "--port 80" "--speed fast" "--method foo"; do
      rc=0
      # shellcheck disable=SC2086
      bash "$src/tools/launch.sh" --no-build --build "$build" --out "$out" $args >"$tmp/launch.out" 2>&1 || rc=$?
      [ "$rc" -eq 64 ] || fail "'$args' exited $rc, expected 64"
      grep -q "^launch: " "$tmp/launch.out" || fail "'$args': no message"
    done
    bash "$src/tools/launch.sh" --no-build --build "$build" --seed 2 >"$tmp/launch.out" 2>&1 || true
    grep -q "did you mean --seeds" "$tmp/launch.out" || fail "--seed: no hint at --seeds"
    bash "$src/tools/launch.sh" --no-build --build "$build" --episodes >"$tmp/launch.out" 2>&1 || true
    grep -q "'--episodes' needs a value" "$tmp/launch.out" || fail "--episodes: no 'needs a value'"
    ;;
  *) echo "unknown path '$path'" >&2; exit 2 ;;
esac
echo "OK ($path): launch ended as expected and left no process behind"
