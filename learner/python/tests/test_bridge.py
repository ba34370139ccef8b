"""memtirl.bridge against imitation's MCE IRL on seals environments (skipped, with the
command that installs it, when imitation is absent; the conversions without imitation run always)."""
import numpy as np
import pytest

import memtirl
from memtirl import bridge


class DenseEnv:
    """The attributes of a seals tabular model env, without seals."""

    def __init__(self, S, A, horizon, seed):
        rng = np.random.default_rng(seed)
        self.transition_matrix = rng.dirichlet(np.ones(S) * 0.3, size=(S, A))
        self.observation_matrix = rng.normal(size=(S, 3))
        self.reward_matrix = self.observation_matrix @ np.array([1.0, -0.5, 0.25])
        self.initial_state_dist = rng.dirichlet(np.ones(S))
        self.horizon = horizon


def test_from_seals_like_env_and_back():
    env = DenseEnv(15, 3, 6, seed=1)
    for feats in ("onehot", "observation", "reward"):
        mdp, theta = bridge.from_seals(env, features=feats)
        assert theta is not None
        np.testing.assert_allclose(bridge.state_reward(mdp, theta), env.reward_matrix, atol=1e-9)
    mdp, theta = bridge.from_seals(env)
    np.testing.assert_allclose(memtirl.dense_transitions(mdp), env.transition_matrix * (env.transition_matrix > 0))
    sa = bridge.state_action_reward(mdp, theta)
    assert sa.shape == (15, 3)


def numpy_mce(env, reward):
    """imitation's recurrences (mce_partition_fh, mce_occupancy_measures) in numpy, as reference."""
    H, T = env.horizon, env.transition_matrix
    S, A, _ = T.shape
    V, Q = np.zeros((H, S)), np.zeros((H, S, A))
    Q[H - 1] = reward[:, None]
    V[H - 1] = np.log(np.exp(Q[H - 1]).sum(axis=1))
    for t in reversed(range(H - 1)):
        Q[t] = reward[:, None] + T @ V[t + 1]
        V[t] = np.log(np.exp(Q[t]).sum(axis=1))
    pi = np.exp(Q - V[:, :, None])
    D = np.zeros((H + 1, S))
    D[0] = env.initial_state_dist
    for t in range(H):
        D[t + 1] = np.einsum("s,sa,sap->p", D[t], pi[t], T)
    return V, pi, D.sum(axis=0)


def check_equal(env, V_ref, pi_ref, D_ref):
    mdp, theta = bridge.from_seals(env)
    sv = memtirl.soft_value_iteration(mdp, theta)
    np.testing.assert_allclose(sv.V[:, :-1].T, V_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(bridge.policy_like_imitation(mdp, sv.log_policy), pi_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(bridge.occupancy_like_imitation(mdp, sv.log_policy), D_ref, rtol=0, atol=1e-9)


def test_matches_imitation_recurrences_in_numpy():
    env = DenseEnv(40, 4, 12, seed=3)
    check_equal(env, *numpy_mce(env, env.reward_matrix))


def seals_envs():
    seals = pytest.importorskip("seals", reason="seals not installed: .venv/bin/pip install seals")
    from seals import base_envs
    from seals.diagnostics import random_trans

    del seals
    envs = [random_trans.RandomTransitionEnv(n_states=60, n_actions=4, branch_factor=5, horizon=20,
                                             random_obs=True, obs_dim=6, generator_seed=s) for s in (1, 2)]
    rng = np.random.default_rng(0)
    envs.append(base_envs.TabularModelMDP(
        transition_matrix=rng.dirichlet(np.ones(30), size=(30, 3)), reward_matrix=rng.normal(size=30),
        horizon=9, initial_state_dist=rng.dirichlet(np.ones(30))))
    for env in envs:
        env.transition_matrix = bridge.normalized_transitions(env)  # seals' rows are float32
    return envs


def test_seals_envs_match_the_recurrences_and_convert_back():
    for env in seals_envs():
        check_equal(env, *numpy_mce(env, env.reward_matrix))
        mdp, theta = bridge.from_seals(env, features="observation" if hasattr(env, "observation_matrix") else "onehot")
        back = bridge.to_seals(mdp, bridge.state_reward(mdp, theta))
        np.testing.assert_allclose(back.reward_matrix, env.reward_matrix, atol=1e-9)
        np.testing.assert_allclose(back.transition_matrix, env.transition_matrix, atol=0)


def test_matches_imitation_mce_on_seals():
    mce = pytest.importorskip(
        "imitation.algorithms.mce_irl",
        reason="imitation not installed: .venv/bin/pip install imitation (pulls torch, about 6 GB)")
    envs = seals_envs()
    for env in envs:
        V, _, pi = mce.mce_partition_fh(env)
        _, Dcum = mce.mce_occupancy_measures(env, pi=pi)
        check_equal(env, V, pi, Dcum)
    trajs = bridge.to_imitation(memtirl.sample_demonstrations(bridge.from_seals(envs[2])[0],
                                                              [envs[2].reward_matrix], 4, seed=1))
    back = bridge.from_imitation(trajs)
    assert len(back) == 4 and back[0].steps == 9
