"""Bridge to the `seals` / `imitation` ecosystem.

seals' tabular environments are dense: transition_matrix (S x A x S),
reward_matrix (S,) or (S, A) (the reward of being in s at each step),
observation_matrix / feature_matrix (S x K), initial_state_dist and a finite
horizon. memtirl's reward r(s, a, s') = theta . phi(s, a, s') is earned on every
step t = 0..T-1, so a state reward becomes state features phi(s) on each row
of s. Neither seals nor imitation is imported here: any object with those
attributes works (install them with `pip install imitation`).

imitation's mce_occupancy_measures counts horizon + 1 time steps (the state
after the last action too); occupancy_like_imitation() gives that count from
memtirl's policy.
"""
from __future__ import annotations

from typing import Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from .dense import mdp_from_dense, sa_array


def normalized_transitions(env) -> np.ndarray:
    """env.transition_matrix in float64 with each row renormalised to sum to 1.

    seals' random environments store float32 rows whose sums are off by up to
    1.2e-7, beyond memtirl's 1e-9 check; give imitation this same matrix
    (env.transition_matrix = normalized_transitions(env)) to compare the two."""
    T = np.asarray(env.transition_matrix, dtype=np.float64)
    return T / T.sum(axis=2, keepdims=True)


def from_seals(env, features: Union[str, np.ndarray] = "onehot",
               discount: float = 1.0) -> Tuple[_core.TabularMdp, Optional[np.ndarray]]:
    """A memtirl MDP from a seals tabular model environment.

    features: "onehot" (S features, phi(s) = e_s; the returned true weights
    are then env.reward_matrix), "observation" (env.observation_matrix, or
    env.feature_matrix; true weights found by least squares when the reward
    is linear in them, else None), "reward" (one feature, the env's reward;
    true weight [1]) or an S x K array. discount 1 = finite horizon
    env.horizon, as imitation's MCE IRL defaults to.
    Returns (mdp, true_theta or None).
    """
    T = normalized_transitions(env)
    S = T.shape[0]
    R = np.asarray(env.reward_matrix, dtype=np.float64)
    if R.ndim != 1:
        raise ValueError("only state rewards (reward_matrix of shape (S,)) map onto state features")
    horizon = env.horizon
    if horizon is None:
        raise ValueError("the environment has no finite horizon")
    theta: Optional[np.ndarray]
    if isinstance(features, str):
        if features == "onehot":
            F, theta = np.eye(S), R.copy()
        elif features == "reward":
            F, theta = R[:, None].copy(), np.ones(1)
        elif features == "observation":
            F = np.asarray(getattr(env, "observation_matrix", None)
                           if getattr(env, "observation_matrix", None) is not None else env.feature_matrix,
                           dtype=np.float64)
            theta, *_ = np.linalg.lstsq(F, R, rcond=None)
            if not np.allclose(F @ theta, R, atol=1e-9):
                theta = None
        else:
            raise ValueError(f"features must be 'onehot', 'observation', 'reward' or an array, got {features!r}")
    else:
        F = np.asarray(features, dtype=np.float64)
        theta, *_ = np.linalg.lstsq(F, R, rcond=None)
        if not np.allclose(F @ theta, R, atol=1e-9):
            theta = None
    start = np.asarray(env.initial_state_dist, dtype=np.float64)
    mdp = mdp_from_dense(T, F, start, discount=discount, horizon=int(horizon),
                         admissible=np.ones(T.shape[:2], dtype=bool))
    return mdp, theta


def state_reward(mdp: _core.TabularMdp, theta: np.ndarray) -> np.ndarray:
    """A learned reward as seals' reward_matrix: S values (the reward of each
    state). Raises ValueError when the reward depends on the action (use
    state_action_reward then)."""
    sa = state_action_reward(mdp, theta)
    r = np.nanmax(sa, axis=1)
    spread = np.nanmax(sa, axis=1) - np.nanmin(sa, axis=1)
    if np.any(spread > 1e-12 * np.maximum(1.0, np.abs(r))):
        raise ValueError("the reward depends on the action: use state_action_reward")
    return np.nan_to_num(r, nan=0.0)


def state_action_reward(mdp: _core.TabularMdp, theta: np.ndarray) -> np.ndarray:
    """S x A expected reward theta . E[phi(s, a, s')] (NaN where a is not admissible)."""
    return sa_array(mdp, _core.row_rewards(mdp, np.asarray(theta, dtype=np.float64)))


def to_seals(mdp: _core.TabularMdp, reward: np.ndarray):
    """A seals TabularModelMDP with memtirl's dynamics and the state reward
    `reward` (S,), e.g. state_reward(mdp, learned theta). Needs seals."""
    from seals import base_envs
    from .dense import dense_transitions

    return base_envs.TabularModelMDP(transition_matrix=dense_transitions(mdp),
                                     reward_matrix=np.asarray(reward, dtype=np.float64),
                                     horizon=mdp.horizon, initial_state_dist=mdp.start)


def _state_indices(obs: np.ndarray, env=None) -> np.ndarray:
    obs = np.asarray(obs)
    if obs.ndim == 1 and np.issubdtype(obs.dtype, np.integer):
        return obs.astype(np.int64)
    if env is None or getattr(env, "observation_matrix", None) is None:
        raise ValueError("observations are vectors: pass the env so they can be matched to states")
    M = np.asarray(env.observation_matrix)
    out = np.empty(len(obs), dtype=np.int64)
    for t, o in enumerate(obs):
        hit = np.nonzero(np.all(M == o, axis=1))[0]
        if len(hit) != 1:
            raise ValueError(f"observation at step {t} matches {len(hit)} states")
        out[t] = hit[0]
    return out


def from_imitation(trajectories: Iterable, env=None, labels: Optional[Sequence[int]] = None) -> List[_core.Trajectory]:
    """memtirl Trajectory objects from imitation Trajectory objects (obs has
    len(acts) + 1 entries: state indices, or observation vectors matched
    against env.observation_matrix)."""
    out = []
    for i, tr in enumerate(trajectories):
        states = _state_indices(tr.obs, env)
        acts = np.asarray(tr.acts).astype(np.int64).ravel()
        out.append(_core.Trajectory(states.tolist(), acts.tolist(),
                                    label=int(labels[i]) if labels is not None else -1, id=i))
    return out


def to_imitation(demos: Iterable[_core.Trajectory]) -> list:
    """imitation Trajectory objects (obs = state indices) from memtirl's. Needs imitation."""
    from imitation.data import types

    return [types.Trajectory(obs=np.asarray(d.states, dtype=np.int64), acts=np.asarray(d.actions, dtype=np.int64),
                             infos=None, terminal=True) for d in demos]


def policy_like_imitation(mdp: _core.TabularMdp, log_policy: np.ndarray) -> np.ndarray:
    """memtirl's finite-horizon log-policy (rows x T) as imitation's pi[t, s, a] (T x S x A)."""
    return np.exp(sa_array(mdp, log_policy, fill=-np.inf))


def occupancy_like_imitation(mdp: _core.TabularMdp, log_policy: np.ndarray,
                             start: Optional[np.ndarray] = None) -> np.ndarray:
    """State occupancy summed over t = 0..T, T = log_policy's columns: the
    Dcum of imitation's mce_occupancy_measures (undiscounted), which counts the
    state after the last action as one more step. memtirl's own forward pass
    sums t = 0..T-1; the extra column only moves that last state distribution
    forward once more (any policy gives the same states at time T)."""
    lp = np.asarray(log_policy)
    ext = np.hstack([lp, lp[:, -1:]])
    return _core.forward_visitation(mdp, ext, start=start, steps=lp.shape[1] + 1).state
