"""memtirl._core: MDP construction (arrays, dense, files, generators), solvers, metrics, stubs."""
import ast
import os
import pathlib

import numpy as np
import pytest

import memtirl

PIP = np.array([0.10, 0.0, 0.0, 0.22, -0.12, 0.44, 0.0, -0.12])
RPP = np.array([0.1508, -0.0754, -0.1131, 0.1961, -0.0302, 0.0, 0.2836, -0.1508])


def random_dense(S, A, K, seed, branching=3):
    rng = np.random.default_rng(seed)
    T = np.zeros((S, A, S))
    for s in range(S):
        for a in range(A):
            nxt = rng.choice(S, size=branching, replace=False)
            T[s, a, nxt] = rng.dirichlet(np.ones(branching))
    return T, rng.normal(size=(S, K)), rng.dirichlet(np.ones(S))


def numpy_soft_vi(T, r_sa, H):
    """Reference: Q_t = r + T V_{t+1}, V_H = 0 (dense numpy)."""
    S, A, _ = T.shape
    V = np.zeros((H + 1, S))
    logpi = np.zeros((H, S, A))
    for t in reversed(range(H)):
        Q = r_sa + T @ V[t + 1]
        m = Q.max(axis=1, keepdims=True)
        V[t] = (m + np.log(np.exp(Q - m).sum(axis=1, keepdims=True)))[:, 0]
        logpi[t] = Q - V[t][:, None]
    return V, logpi


def test_onion_mdp_shape():
    m = memtirl.onion_mdp()
    assert (m.num_states, m.num_actions, m.num_features, m.num_rows) == (126, 7, 8, 240)
    assert abs(m.start.sum() - 1) < 1e-12
    assert memtirl.onion_mdp("single").start.max() == 1.0
    with pytest.raises(ValueError, match="unknown start mode"):
        memtirl.onion_mdp("nowhere")


def test_dense_soft_vi_and_occupancy_match_numpy():
    T, F, start = random_dense(20, 3, 4, seed=5)
    m = memtirl.mdp_from_dense(T, F, start, discount=1.0, horizon=7)
    theta = np.array([0.3, -0.2, 0.5, 0.1])
    sv = memtirl.soft_value_iteration(m, theta)
    V, logpi = numpy_soft_vi(T, np.repeat((F @ theta)[:, None], 3, axis=1), 7)
    np.testing.assert_allclose(sv.V.T, V, atol=1e-12)
    np.testing.assert_allclose(memtirl.sa_array(m, sv.log_policy), logpi, atol=1e-12)
    vis = memtirl.forward_visitation(m, sv.log_policy)
    D, occ = start.copy(), np.zeros(20)
    for t in range(7):
        occ += D
        D = np.einsum("s,sa,sap->p", D, np.exp(logpi[t]), T)
    np.testing.assert_allclose(vis.state, occ, atol=1e-12)
    np.testing.assert_allclose(vis.features, occ @ F, atol=1e-10)
    sv2, vis2 = memtirl.soft_occupancy(m, theta)
    np.testing.assert_array_equal(sv2.V, sv.V)
    np.testing.assert_array_equal(vis2.row, vis.row)
    np.testing.assert_allclose(memtirl.dense_transitions(m), T, atol=0)


def test_feature_supports_agree():
    T, F, start = random_dense(12, 2, 3, seed=2)
    S, A = 12, 2
    m_state = memtirl.mdp_from_dense(T, F, start, discount=0.9)
    m_sa = memtirl.mdp_from_dense(T, np.repeat(F[:, None, :], A, axis=1), start, discount=0.9)
    m_tr = memtirl.mdp_from_dense(T, np.broadcast_to(F[:, None, None, :], (S, A, S, 3)), start, discount=0.9)
    theta = np.array([1.0, -0.5, 0.2])
    vals = [memtirl.soft_value_iteration_discounted(x, theta).V for x in (m_state, m_sa, m_tr)]
    np.testing.assert_allclose(vals[0], vals[1], atol=1e-12)
    np.testing.assert_allclose(vals[0], vals[2], atol=1e-12)
    assert memtirl.optimal_policy(m_state, theta).policy.shape == (S,)


def test_successor_lists_errors_name_the_problem():
    args = dict(num_states=2, num_actions=1, row_state=[0, 1], row_action=[0, 0], row_begin=[0, 1, 2],
                next=[1, 0], prob=[1.0, 1.0], features=np.eye(2), start=[1.0, 0.0], support="state")
    m = memtirl.TabularMdp.from_successors(**args)
    assert m.num_nonzeros == 2
    with pytest.raises(ValueError, match="prob"):
        memtirl.TabularMdp.from_successors(**{**args, "prob": [0.5, 1.0]})
    with pytest.raises(ValueError, match="support"):
        memtirl.TabularMdp.from_successors(**{**args, "support": "edge"})
    with pytest.raises(ValueError, match="start"):
        memtirl.TabularMdp.from_successors(**{**args, "start": [1.0]})
    with pytest.raises(ValueError):
        memtirl.TabularMdp.from_successors(**{**args, "next": [5, 0]})
    with pytest.raises(ValueError, match="discount"):
        m.discount = 0.0
    with pytest.raises(ValueError):
        memtirl.soft_value_iteration(m, np.ones(3))


def test_file_and_generator_roundtrip(tmp_path):
    with pytest.raises(OSError):
        memtirl.load_mdp(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    with pytest.raises((ValueError, OSError), match="bad.json"):
        memtirl.load_mdp(str(bad))
    p = memtirl.garnet(states=30, actions=3, features=5, seed=4)
    assert p.mdp.num_states == 30 and p.weights.shape == (3, 5)
    with pytest.raises(ValueError):
        memtirl.gridworld(size=7, block=2)
    with pytest.raises(TypeError):
        memtirl.highway(no_such_parameter=1)


def test_problem_matches_memtirl_problem_file(tmp_path):
    """The generator binding builds the same MDP as the memtirl-problem file the CLI reads."""
    exe = pathlib.Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).parent / "bin" / "memtirl-problem"
    if not exe.exists():
        pytest.skip(f"{exe} not built (build the memtirl-problem target)")
    import subprocess
    mdp_file = tmp_path / "g.mdp.json"
    r = subprocess.run([str(exe), "gridworld", "--seed", "9", "--mdp-out", str(mdp_file),
                        "--behaviours-out", str(tmp_path / "g.ini")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    files = [mdp_file]
    a = memtirl.load_mdp(str(files[0]))
    b = memtirl.gridworld(seed=9).mdp
    for attr in ("row_state", "row_action", "phi", "start"):
        np.testing.assert_allclose(getattr(a, attr), getattr(b, attr), atol=1e-12)
    for x, y in zip(a.transitions, b.transitions):
        np.testing.assert_allclose(x, y, atol=1e-12)


def test_metrics():
    m = memtirl.onion_mdp()
    same = memtirl.inverse_learning_error(m, PIP, PIP)
    assert same.ile == 0 and same.ile_start == 0
    other = memtirl.inverse_learning_error(m, PIP, RPP)
    assert other.ile > 0 and other.ile_pct > 0
    labels, asg = [0, 0, 1, 1], [1, 1, 0, 0]
    mean = memtirl.mean_inverse_learning_error(m, [PIP, RPP], labels, [RPP, PIP], asg)
    assert mean.ile == pytest.approx(0, abs=1e-9)
    evd = memtirl.expected_value_difference(m, [PIP, RPP], labels, [PIP, RPP], asg)
    assert evd > 0
    matched = memtirl.matched_inverse_learning_error(m, [PIP, RPP], labels, [RPP, PIP], asg)
    assert list(matched.match) == [1, 0]
    assert memtirl.adjusted_rand_index(labels, asg) == 1.0
    assert memtirl.normalized_mutual_information(labels, asg) == pytest.approx(1.0)
    assert memtirl.pairwise_f_score(labels, [0, 1, 0, 1]) == 0.0
    assert memtirl.count_clusters([3, 3, 5]) == 2
    with pytest.raises(ValueError):
        memtirl.adjusted_rand_index([0, 1], [0])


def test_stubs_cover_the_module():
    stub = pathlib.Path(memtirl.__file__).with_name("_core.pyi")
    tree = ast.parse(stub.read_text())
    declared = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(memtirl._core) if not n.startswith("_")}
    assert public - declared == set(), "names missing from _core.pyi"
    assert declared - public == set(), "stubs for names the module lacks"
