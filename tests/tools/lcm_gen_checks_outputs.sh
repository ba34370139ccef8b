#!/usr/bin/env bash
# The project's lcm-gen step must fail the build when lcm-gen does not write
# a file it should have (Debian's lcm-gen 1.3.1 exits 0 even then), and must
# pass for a good type.
set -euo pipefail
src="$1"
lcmgen=$(command -v lcm-gen)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() {  # lcm file, expected outputs...
  local f="$1"; shift
  local expected
  expected=$(IFS=';'; echo "$*")
  cmake -DLCM_GEN="$lcmgen" -DOUT="$tmp/out" "-DLCM_FILES=$f" "-DEXPECTED=$expected" \
        -P "$src/cmake/run_lcm_gen.cmake"
}
# A type whose name does not match its file: lcm-gen writes other_t files.
printf 'package memtirl;\nstruct other_t { int64_t utime; }\n' >"$tmp/bad_t.lcm"
if run "$tmp/bad_t.lcm" "$tmp/out/c/memtirl_bad_t.c" >"$tmp/log" 2>&1; then
  cat "$tmp/log"; echo "FAIL: a missing output was not detected" >&2; exit 1
fi
grep -q "lcm-gen did not write" "$tmp/log" || { cat "$tmp/log"; echo "FAIL: no clear message" >&2; exit 1; }
# A syntax error.
printf 'package memtirl;\nstruct broken_t { int64_t utime \n' >"$tmp/broken_t.lcm"
if run "$tmp/broken_t.lcm" "$tmp/out/c/memtirl_broken_t.c" >"$tmp/log" 2>&1; then
  cat "$tmp/log"; echo "FAIL: a syntax error was not detected" >&2; exit 1
fi
# A good type passes.
printf 'package memtirl;\nstruct good_t { int64_t utime; int64_t seq; }\n' >"$tmp/good_t.lcm"
run "$tmp/good_t.lcm" "$tmp/out/c/memtirl_good_t.c" "$tmp/out/c/memtirl_good_t.h" \
    "$tmp/out/cpp/memtirl/good_t.hpp" "$tmp/out/java/memtirl/good_t.java"
echo "OK: missing lcm-gen outputs fail the build; good types pass"
