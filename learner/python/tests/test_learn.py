"""Every learning method from Python: results as numpy, kwargs, errors, progress, Ctrl-C."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import memtirl

PIP = np.array([0.10, 0.0, 0.0, 0.22, -0.12, 0.44, 0.0, -0.12])
RPP = np.array([0.1508, -0.0754, -0.1131, 0.1961, -0.0302, 0.0, 0.2836, -0.1508])


@pytest.fixture(scope="module")
def onion():
    m = memtirl.onion_mdp()
    demos = memtirl.sample_demonstrations(m, [PIP, RPP], 16, seed=3)
    return m, demos


def check_result(r, m, n):
    D = r.num_behaviours
    assert r.weights.shape == (D, m.num_features)
    assert r.mixture.shape == (D,) and abs(r.mixture.sum() - 1) < 1e-9
    assert r.assignment.shape == (n,) and r.assignment.min() >= 0 and r.assignment.max() < D
    assert r.policies.shape == (D, m.num_states) and r.policies.dtype == np.int8
    assert sorted(np.concatenate(r.demos).tolist()) == list(range(n))
    assert np.isfinite(r.objective)


@pytest.mark.parametrize("method", ["memtirl", "emmlirl", "dpmbirl", "maxent"])
def test_every_method(onion, method):
    m, demos = onion
    assert method in memtirl.method_names()
    kw = {"max_clusters": 2} if method == "emmlirl" else {}
    if method == "dpmbirl":
        kw["max_iterations"] = 200
    r = memtirl.learn(method, m, demos, seed=2, **kw)
    check_result(r, m, len(demos))
    labels = [d.label for d in demos]
    if method in ("memtirl", "emmlirl"):
        assert memtirl.adjusted_rand_index(labels, r.assignment.tolist()) == 1.0
        ile = memtirl.mean_inverse_learning_error(m, [PIP, RPP], labels, list(r.weights), r.assignment.tolist())
        assert ile.ile_pct < 5
    if method == "maxent":
        assert r.num_behaviours == 1


def test_params_as_kwargs(onion):
    m, demos = onion
    pairs = [(d.states, d.actions) for d in demos]
    r = memtirl.learn("memtirl", m, pairs, seed=1, selection="lambda", likelihood="causal", restarts=1, noise=False)
    check_result(r, m, len(demos))
    with pytest.raises(ValueError, match="no_such"):
        memtirl.learn("memtirl", m, demos, no_such=1.0)
    with pytest.raises(ValueError, match="known"):
        memtirl.learn("nope", m, demos)
    with pytest.raises(ValueError):
        memtirl.learn("maxent", m, [([0, 1], [6])])


def test_progress_callback_and_cancel(onion):
    m, demos = onion
    seen = []
    memtirl.learn("maxent", m, demos, progress=lambda p: seen.append(p.iteration))
    assert seen
    with pytest.raises(memtirl.Cancelled):
        memtirl.learn("memtirl", m, demos, progress=lambda p: False)

    class Boom(Exception):
        pass

    def boom(p):
        raise Boom()

    with pytest.raises(Boom):
        memtirl.learn("memtirl", m, demos, progress=boom)


# EM-MLIRL and DPM-BIRL are asked at every solve within an iteration; at
# these sizes one of their iterations takes longer than the limit below
# (EM-MLIRL at 1,000 states, on a loaded 2-core machine: 46 s for its first
# iteration, at most 3.1 s between two reports).
LONG_RUNS = {
    "memtirl": (400, "restarts=20, max_clusters=8"),
    "emmlirl": (1000, "clusters=3, restarts=5"),
    "dpmbirl": (2000, ""),
}


@pytest.mark.parametrize("method", sorted(LONG_RUNS))
def test_ctrl_c_interrupts_a_long_run(method):
    """SIGINT during learn() raises KeyboardInterrupt within an iteration, not at the end."""
    states, kw = LONG_RUNS[method]
    code = textwrap.dedent(f"""
        import sys, time, memtirl
        p = memtirl.garnet(states={states}, actions=4, features=12, experts=3, seed=5)
        demos = memtirl.sample_demonstrations(p.mdp, list(p.weights), 60, seed=1)
        print("ready", flush=True)
        t = time.monotonic()
        try:
            memtirl.learn("{method}", p.mdp, demos, {kw})
            print("finished", time.monotonic() - t)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - t, flush=True)
            sys.exit(3)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    t = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 3, out
    # Exit code 3 already says the run was cut short; the bound allows for a
    # machine shared with other tests (EM-MLIRL once answered in 20.8 s there).
    assert time.monotonic() - t < 30, out


def test_gil_is_released():
    """A Python thread keeps running while C++ solves (it would stall if the GIL were held)."""
    import threading
    p = memtirl.garnet(states=20000, actions=4, features=8, seed=1)
    theta = p.weights[0]
    state = {"stop": False, "tick": 0}

    def spin():
        while not state["stop"]:
            state["tick"] += 1

    th = threading.Thread(target=spin)
    th.start()
    time.sleep(0.05)
    before = state["tick"]
    memtirl.soft_value_iteration(p.mdp, theta, steps=300)
    during = state["tick"] - before
    state["stop"] = True
    th.join()
    assert during > 10000


def test_trajectory_files(tmp_path, onion):
    m, demos = onion
    path = str(tmp_path / "demos.json")
    memtirl.save_trajectories(path, demos)
    back = memtirl.load_trajectories(path, m)
    assert [d.actions for d in back] == [d.actions for d in demos]
    f = memtirl.empirical_feature_counts(m, demos)
    np.testing.assert_allclose(f, np.mean([memtirl.feature_counts(m, d) for d in demos], axis=0))
    prob, opt, det = memtirl.expert_policy(m, PIP)
    assert det and prob.shape == (m.num_rows, 1) and opt.shape == (1, m.num_states)
