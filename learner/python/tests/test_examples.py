"""The examples run: the seals ME-MTIRL script finds two behaviours; the LCM script documents itself."""
import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


def test_seals_two_rewards():
    pytest.importorskip("seals", reason="seals not installed: .venv/bin/pip install seals")
    r = subprocess.run([sys.executable, str(EXAMPLES / "seals_two_rewards.py"), "--states", "30", "--demos", "30",
                        "--seed", "4"], capture_output=True, text=True, timeout=100, env=os.environ)
    assert r.returncode == 0, r.stderr
    assert "ME-MTIRL: 2 behaviours" in r.stdout, r.stdout
    assert "matched ILE" in r.stdout


def test_lcm_example_usage():
    script = str(EXAMPLES / "lcm_learn_request.py")
    r = subprocess.run([sys.executable, script, "--help"], capture_output=True, text=True, env=os.environ)
    assert r.returncode == 0 and "LEARN_REQUEST" in r.stdout
    env = {k: v for k, v in os.environ.items() if k != "MEMTIRL_KEY_FILE"}
    r = subprocess.run([sys.executable, script], capture_output=True, text=True, env=env)
    assert r.returncode == 64 and "--key-file" in r.stderr
    r = subprocess.run([sys.executable, script, "--key-file", "/nonexistent/key"], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 66 and "/nonexistent/key" in r.stderr
