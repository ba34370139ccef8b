#!/usr/bin/env bash
# Creates (or completes) the Python venv of the Python package's tests
# (learner/python, docs/python.md) at .venv in the repository, from Debian's
# python3 with pip from PyPI only: numpy, pytest, lcm, pybind11 (>= 2.12, for
# numpy 2), seals (with gymnasium; for the bridge tests and example). Idempotent: does nothing when every package imports.
#   tools/python-venv.sh [VENV_DIR]
# imitation (for the comparison test against its MCE IRL; pulls torch,
# about 6 GB) is not installed here: .venv/bin/pip install imitation
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${1:-$here/.venv}"
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import numpy, pytest, lcm, pybind11, seals" 2>/dev/null; then
  echo "python-venv: $venv ready"
  exit 0
fi
/usr/bin/python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check numpy pytest lcm "pybind11>=2.12" seals
echo "python-venv: $venv created"
