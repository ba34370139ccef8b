#!/usr/bin/env bash
# Regenerates docs/benchmarks.md: generates every benchmark problem, runs
# memtirl-experiment for each (problem, method) with the seeds and sizes below,
# and fills the template tools/benchmarks/benchmarks.md.in with the commands
# and the tables memtirl-bench-table makes from the experiments' CSVs. Nothing
# in the tables is typed by hand. --quick runs the same pipeline on small
# instances (the ctest integration test).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="build"
work=""
doc=""
threads=2
quick=0
seeds=10
seeds_given=0
template="$here/tools/benchmarks/benchmarks.md.in"

usage() {
  cat <<USAGE
usage: tools/benchmarks.sh [options]
Regenerates docs/benchmarks.md from fresh runs (about 25 CPU minutes, docs/benchmarks.md
says how long it took). Run it from the repository root after building memtirl-problem,
memtirl-experiment and memtirl-bench-table; the printed commands are relative to it.

options:
  --quick        small instances, 2-3 seeds, one or two sizes (about 15 CPU seconds;
                 the ctest integration test); the document goes to WORK/benchmarks.md
  --build DIR    build folder holding bin/ (default build)
  --work DIR     folder for problems, CSVs and tables (default build/benchmarks, or
                 build/benchmarks-quick with --quick); emptied first
  --doc FILE     where the document goes (default docs/benchmarks.md, with --quick
                 WORK/benchmarks.md)
  --threads J    parallel runs per experiment (default 2; results do not depend on it)
  --seeds K      seeds per cell (default 10; --quick 2)
  -h, --help     this text

exit codes: 0 written; 64 bad option; 66 a binary or the template is missing;
            70 an experiment or table failed (its log is named).
The meanings are the project's one table (README.md, "Exit codes").
USAGE
}

while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1; shift ;;
    --build|--work|--doc|--threads|--seeds)
      [ $# -ge 2 ] || { echo "benchmarks.sh: $1 needs a value" >&2; exit 64; }
      case "$1" in
        --build) build="$2" ;; --work) work="$2" ;; --doc) doc="$2" ;;
        --threads|--seeds)
          [[ "$2" =~ ^[1-9][0-9]{0,2}$ ]] || { echo "benchmarks.sh: $1 must be an integer 1..999, got '$2'" >&2; exit 64; }
          if [ "$1" = --threads ]; then threads="$2"; else seeds="$2"; seeds_given=1; fi ;;
      esac
      shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "benchmarks.sh: unknown option $1 (see --help)" >&2; exit 64 ;;
  esac
done
if [ "$quick" = 1 ]; then
  [ -n "$work" ] || work="$build/benchmarks-quick"
  [ -n "$doc" ] || doc="$work/benchmarks.md"
  [ "$seeds_given" = 1 ] || seeds=2
else
  [ -n "$work" ] || work="$build/benchmarks"
  [ -n "$doc" ] || doc="docs/benchmarks.md"
fi
bin="$build/bin"
for b in memtirl-problem memtirl-experiment memtirl-bench-table; do
  [ -x "$bin/$b" ] || { echo "benchmarks.sh: $bin/$b not found (build it first)" >&2; exit 66; }
done
[ -r "$template" ] || { echo "benchmarks.sh: template $template missing" >&2; exit 66; }

# The learners are single-threaded per run; keep the libraries that could
# start their own threads from competing with the run pool.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

rm -rf "$work"
mkdir -p "$work/problems"
p="$work/problems"
t_start=$(date +%s.%N)
: > "$work/timing.tsv"

# run NAME CMD... : runs one command, logs it, appends to NAME's command list
# and records its wall and CPU time (user + system of the process and its
# threads, from /usr/bin/time).
run() {
  local name="$1"; shift
  mkdir -p "$work/$name"
  printf '%s\n' "$*" >> "$work/$name/commands.txt"
  if ! /usr/bin/time -f '%e %U %S' -o "$work/$name/time.$$" "$@" > "$work/$name/last.log" 2>&1; then
    echo "benchmarks.sh: failed: $*" >&2
    tail -5 "$work/$name/last.log" >&2
    echo "benchmarks.sh: log in $work/$name/last.log" >&2
    exit 70
  fi
  cat "$work/$name/last.log" >> "$work/$name/log.txt"
  read -r wall user sys < "$work/$name/time.$$"
  rm -f "$work/$name/time.$$"
  printf '%s\t%s\t%s\n' "$name" "$wall" "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')" >> "$work/timing.tsv"
}

# suite NAME K "N LIST" EXPERIMENT-ARGS... : every method on one problem.
# K is the number of true behaviours, given to EM-MLIRL as its known K; a
# second EM-MLIRL run with K = 2 is added when K is not 2.
suite() {
  local name="$1" k="$2" sizes="$3"; shift 3
  local common=("$@" --n "$sizes" --seeds "$seeds" --threads "$threads" --no-plot)
  run "$name" "$bin/memtirl-experiment" "${common[@]}" --methods maxent,memtirl,emmlirl,dpmbirl \
      --param "emmlirl:clusters=$k" --out "$work/$name/main"
  local tables=("$work/$name/main/ile_detail.csv@emmlirl=emmlirl K=$k (known)")
  if [ "$k" != 2 ]; then
    run "$name" "$bin/memtirl-experiment" "${common[@]}" --methods emmlirl --out "$work/$name/k2"
    tables+=("$work/$name/k2/ile_detail.csv@emmlirl=emmlirl K=2")
  else
    tables=("$work/$name/main/ile_detail.csv@emmlirl=emmlirl K=2 (known)")
  fi
  "$bin/memtirl-bench-table" "${tables[@]}" > "$work/$name/table.md" \
    || { echo "benchmarks.sh: memtirl-bench-table failed on $name" >&2; exit 70; }
  "$bin/memtirl-bench-table" --tsv "${tables[@]}" > "$work/$name/table.tsv" \
    || { echo "benchmarks.sh: memtirl-bench-table failed on $name" >&2; exit 70; }
}

problem() { # NAME ARGS... : one memtirl-problem call, listed with the suite that uses it
  local name="$1"; shift
  run "$name" "$bin/memtirl-problem" "$@"
}

if [ "$quick" = 1 ]; then
  onion_n=4; eps_n=8; gw_n=6; hw_n=3; ow_n=4; ga_n=6
  gw=(--size 4 --block 2); hw=(--cells 4 --car-size 1); ow=(--size 8); ga=(--states 30)
else
  onion_n=4,16,64; eps_n=16,64; gw_n=6,24; hw_n=6; ow_n=8,32; ga_n=6,24
  gw=(); hw=(); ow=(--size 16); ga=()
fi

suite onion-default 2 "$onion_n"
suite onion-uniform 2 "$onion_n" --start uniform
suite onion-eps 2 "$eps_n" --expert eps:0.2
problem gridworld gridworld "${gw[@]}" --out "$p/gridworld"
suite gridworld 3 "$gw_n" --mdp "$p/gridworld.mdp.json" --random-experts 3:"$([ "$quick" = 1 ] && echo 2 || echo 5)"
problem highway highway "${hw[@]}" --out "$p/highway"
suite highway 3 "$hw_n" --mdp "$p/highway.mdp.json" --experts "$p/highway.experts.ini"
problem objectworld objectworld "${ow[@]}" --out "$p/objectworld"
suite objectworld 2 "$ow_n" --mdp "$p/objectworld.mdp.json" --experts "$p/objectworld.experts.ini"
problem garnet garnet "${ga[@]}" --out "$p/garnet"
suite garnet 3 "$ga_n" --mdp "$p/garnet.mdp.json" --random-experts 3:3

t_end=$(date +%s.%N)
total_wall=$(awk -v a="$t_start" -v b="$t_end" 'BEGIN { printf "%.0f", b - a }')
total_cpu=$(awk -F'\t' '{s += $3} END {printf "%.0f", s}' "$work/timing.tsv")
{
  echo "| suite | wall s | CPU s |"
  echo "|---|---:|---:|"
  awk -F'\t' '{w[$1] += $2; c[$1] += $3; if (!($1 in o)) { o[$1] = n++ ; k[n-1] = $1 } }
    END { for (i = 0; i < n; i++) printf "| %s | %.0f | %.0f |\n", k[i], w[k[i]], c[k[i]] }' "$work/timing.tsv"
  printf '| **total** | **%s** | **%s** |\n' "$total_wall" "$total_cpu"
} > "$work/timing.md"
load=$(cut -d' ' -f1-3 /proc/loadavg)

# Fill the template: a line "@@SUITE name@@" becomes the suite's commands and
# table, "@@TIMING@@" the timing table, "@@RUN@@" one line saying when and how.
mode="full"; [ "$quick" = 1 ] && mode="quick (--quick)"
awk -v work="$work" -v mode="$mode" -v seeds="$seeds" -v threads="$threads" \
    -v date="$(date -u '+%Y-%m-%d %H:%M UTC')" -v load="$load" -v commit="$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)" '
  /^@@SUITE [a-z-]+@@$/ {
    name = substr($2, 1, length($2) - 2)
    print "```sh"
    while ((getline line < (work "/" name "/commands.txt")) > 0) print line
    close(work "/" name "/commands.txt")
    print "```"
    print ""
    while ((getline line < (work "/" name "/table.md")) > 0) print line
    close(work "/" name "/table.md")
    next
  }
  /^@@TIMING@@$/ {
    while ((getline line < (work "/timing.md")) > 0) print line
    close(work "/timing.md")
    next
  }
  /^@@RUN@@$/ {
    printf "Generated by `tools/benchmarks.sh` (%s mode, %s seeds per cell, %s threads) on %s at commit %s; load average at the end %s.\n", mode, seeds, threads, date, commit, load
    next
  }
  { print }
' "$template" > "$doc.tmp"
if grep -q '@@' "$doc.tmp"; then
  echo "benchmarks.sh: unfilled marker in $doc.tmp" >&2
  exit 70
fi
mv "$doc.tmp" "$doc"
echo "benchmarks.sh: wrote $doc (wall $total_wall s, CPU $total_cpu s)"
