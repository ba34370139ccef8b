#!/usr/bin/env bash
# The README's test command: installs dependencies, builds the whole tree in
# build/ (Release) and runs every test (unit and integration) under ctest.
#   tools/run-tests.sh [BUILD_DIR] [extra ctest args...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
shift || true
bash "$here/tools/install-deps.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure --timeout 900 "$@"
