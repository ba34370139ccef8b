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
reuse=0
partial=0
resume=0
only=""
hw_seeds_opt=""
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
  --reuse        run nothing: refill the template from the CSVs, commands and times
                 already in WORK (after editing the template's text)
  --resume       keep WORK: suites with a finished table there are kept, and of the
                 others every command that already finished (same command line) is
                 not run again but its recorded times are used (after an
                 interrupted run; every run is deterministic, so the tables are
                 those of an uninterrupted run)
  --partial      write the document even if a suite has no table in WORK (its
                 section then says so)
  --only LIST    run only these suites (comma-separated: onion-default, onion-uniform,
                 onion-eps, gridworld, objectworld, garnet, highway); the document
                 needs the others' tables in WORK already (with --resume)
  --highway-seeds K  seeds of the highway suite (default min(3, --seeds))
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
    --reuse) reuse=1; shift ;;
    --resume) resume=1; shift ;;
    --partial) partial=1; shift ;;
    --build|--work|--doc|--threads|--seeds|--only|--highway-seeds)
      [ $# -ge 2 ] || { echo "benchmarks.sh: $1 needs a value" >&2; exit 64; }
      case "$1" in
        --build) build="$2" ;; --work) work="$2" ;; --doc) doc="$2" ;; --only) only=",$2," ;;
        --highway-seeds)
          [[ "$2" =~ ^[1-9][0-9]{0,2}$ ]] || { echo "benchmarks.sh: $1 must be an integer 1..999, got '$2'" >&2; exit 64; }
          hw_seeds_opt="$2" ;;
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

p="$work/problems"
t_start=$(date +%s.%N)
if [ "$reuse" = 0 ] && [ "$resume" = 0 ]; then
  rm -rf "$work"
fi
mkdir -p "$p"
[ -e "$work/timing.tsv" ] || : > "$work/timing.tsv"

# run NAME CMD... : runs one command, logs it, appends to NAME's command list
# and records its wall and CPU time (user + system of the process and its
# threads, from /usr/bin/time).
run() {
  local name="$1"; shift
  mkdir -p "$work/$name"
  printf '%s\n' "$*" >> "$work/$name/commands.txt"
  # A command that already finished in WORK (same command line) is not run
  # again with --resume; its recorded times are used.
  local key
  key="$work/$name/done.$(printf '%s' "$*" | md5sum | cut -c1-16)"
  if [ "$resume" = 1 ] && [ -s "$key" ]; then
    cat "$key" >> "$work/timing.tsv"
    return 0
  fi
  if ! /usr/bin/time -f '%e %U %S' -o "$work/$name/time.$$" "$@" > "$work/$name/last.log" 2>&1; then
    echo "benchmarks.sh: failed: $*" >&2
    tail -5 "$work/$name/last.log" >&2
    echo "benchmarks.sh: log in $work/$name/last.log" >&2
    exit 70
  fi
  cat "$work/$name/last.log" >> "$work/$name/log.txt"
  read -r wall user sys < "$work/$name/time.$$"
  rm -f "$work/$name/time.$$"
  printf '%s\t%s\t%s\n' "$name" "$wall" "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')" > "$key"
  cat "$key" >> "$work/timing.tsv"
}

# suite NAME K "N LIST" SEEDS EXPERIMENT-ARGS... : every method on one problem.
# K is the number of true behaviours, given to EM-MLIRL as its known K; a
# second EM-MLIRL run with K = 2 is added when K is not 2.
wanted() { # NAME: whether this run makes suite NAME
  if [ -n "$only" ] && [[ "$only" != *",$1,"* ]]; then return 1; fi
  if [ "$resume" = 1 ] && [ -s "$work/$1/table.tsv" ]; then return 1; fi
  return 0
}

# start NAME: a suite (re)starts: its command list and its lines in the
# timing table are rebuilt (finished commands are replayed by run).
started=","
start() {
  [[ "$started" == *",$1,"* ]] && return 0
  started+="$1,"
  mkdir -p "$work/$1"
  rm -f "$work/$1/commands.txt"
  awk -F'\t' -v n="$1" '$1 != n' "$work/timing.tsv" > "$work/timing.tsv.tmp"
  mv "$work/timing.tsv.tmp" "$work/timing.tsv"
}

suite() {
  local name="$1" k="$2" sizes="$3" nseeds="$4"; shift 4
  wanted "$name" || return 0
  start "$name"
  local common=("$@" --n "$sizes" --seeds "$nseeds" --threads "$threads" --no-plot)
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
  wanted "$name" || return 0
  start "$name"
  run "$name" "$bin/memtirl-problem" "$@"
}

# Sizes: the full set fits 30 minutes of the 2-core machine (docs/benchmarks.md,
# "Cost"); the highway is the expensive one (about 50 CPU s per ME-MTIRL run
# and 90 per EM-MLIRL run at N = 6), hence its fewer seeds.
if [ "$quick" = 1 ]; then
  onion_n=4; eps_n=8; gw_n=6; hw_n=3; ow_n=4; ga_n=6; hw_seeds=1
  gw=(--size 4 --block 2); hw=(--cells 3 --car-size 1 --horizon 10); ow=(--size 6); ga=(--states 20)
  gw_k=2
else
  onion_n=4,16,64; eps_n=16,64; gw_n=6,24; hw_n=6; ow_n=8,16; ga_n=6,24; hw_seeds=${hw_seeds_opt:-$(( seeds < 3 ? seeds : 3 ))}
  gw=(); hw=(); ow=(--size 10); ga=()
  gw_k=5
fi

if [ "$reuse" = 0 ]; then
  suite onion-default 2 "$onion_n" "$seeds"
  suite onion-uniform 2 "$onion_n" "$seeds" --start uniform
  suite onion-eps 2 "$eps_n" "$seeds" --expert eps:0.2
  problem gridworld gridworld "${gw[@]}" --out "$p/gridworld"
  suite gridworld 3 "$gw_n" "$seeds" --mdp "$p/gridworld.mdp.json" --random-experts "3:$gw_k"
  problem objectworld objectworld "${ow[@]}" --out "$p/objectworld"
  suite objectworld 2 "$ow_n" "$seeds" --mdp "$p/objectworld.mdp.json" --experts "$p/objectworld.experts.ini"
  problem garnet garnet "${ga[@]}" --out "$p/garnet"
  suite garnet 3 "$ga_n" "$seeds" --mdp "$p/garnet.mdp.json" --random-experts 3:3
  problem highway highway "${hw[@]}" --out "$p/highway"
  suite highway 3 "$hw_n" "$hw_seeds" --mdp "$p/highway.mdp.json" --experts "$p/highway.experts.ini"
  # Wall time as the sum of the suites' (a resumed run adds its own).
  awk -F'\t' '{s += $2} END {printf "%.0f\n", s}' "$work/timing.tsv" > "$work/total_wall"
  cut -d' ' -f1-3 /proc/loadavg > "$work/load"
  date -u '+%Y-%m-%d %H:%M UTC' > "$work/date"
  git -C "$here" rev-parse --short HEAD > "$work/commit" 2>/dev/null || echo unknown > "$work/commit"
else
  for f in timing.tsv total_wall load date commit; do
    [ -r "$work/$f" ] || { echo "benchmarks.sh: --reuse: $work/$f missing (run without --reuse first)" >&2; exit 66; }
  done
fi

for name in onion-default onion-uniform onion-eps gridworld objectworld garnet highway; do
  [ -s "$work/$name/table.md" ] || [ "$partial" = 1 ] \
    || { echo "benchmarks.sh: no table for $name in $work yet (run it, or --resume)" >&2; exit 70; }
done
total_wall=$(cat "$work/total_wall")
total_cpu=$(awk -F'\t' '{s += $3} END {printf "%.0f", s}' "$work/timing.tsv")
{
  echo "| suite | wall s | CPU s |"
  echo "|---|---:|---:|"
  awk -F'\t' '{w[$1] += $2; c[$1] += $3; if (!($1 in o)) { o[$1] = n++ ; k[n-1] = $1 } }
    END { for (i = 0; i < n; i++) printf "| %s | %.0f | %.0f |\n", k[i], w[k[i]], c[k[i]] }' "$work/timing.tsv"
  printf '| **total** | **%s** | **%s** |\n' "$total_wall" "$total_cpu"
} > "$work/timing.md"
load=$(cat "$work/load")

# Fill the template: a line "@@SUITE name@@" becomes the suite's commands and
# table, "@@TIMING@@" the timing table, "@@RUN@@" one line saying when and how.
mode="full"; [ "$quick" = 1 ] && mode="quick (--quick)"
awk -v work="$work" -v mode="$mode" -v seeds="$seeds" -v threads="$threads" \
    -v date="$(cat "$work/date")" -v load="$load" -v commit="$(cat "$work/commit")" '
  /^@@SUITE [a-z-]+@@$/ {
    name = substr($2, 1, length($2) - 2)
    c = 0
    while ((getline line < (work "/" name "/commands.txt")) > 0) cmd[++c] = line
    close(work "/" name "/commands.txt")
    if (c > 0) {
      print "```sh"
      for (i = 1; i <= c; i++) print cmd[i]
      print "```"
      print ""
    }
    n = 0
    while ((getline line < (work "/" name "/table.md")) > 0) { print line; n++ }
    close(work "/" name "/table.md")
    if (n == 0) print "*Not run in this regeneration (`--partial`; see \"Cost\").*"
    next
  }
  /^@@TIMING@@$/ {
    while ((getline line < (work "/timing.md")) > 0) print line
    close(work "/timing.md")
    next
  }
  /^@@RUN@@$/ {
    printf "Generated by `tools/benchmarks.sh` (%s mode, %s seeds per cell unless the command says otherwise, %s threads) on %s at commit %s (the tables depend on the code only, not on the threads or the load); load average of the machine at the end %s.\n", mode, seeds, threads, date, commit, load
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
