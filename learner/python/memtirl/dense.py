"""Dense numpy views of memtirl's sparse MDPs, and MDPs from dense arrays.

memtirl stores transitions as CSR over the admissible (state, action) rows;
most Python IRL code (seals, imitation) uses a dense S x A x S tensor and
state features. These helpers convert between the two.
"""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from . import _core


def mdp_from_dense(
    transition: np.ndarray,
    features: np.ndarray,
    start: np.ndarray,
    *,
    discount: float = 0.99,
    horizon: int = 50,
    admissible: Optional[np.ndarray] = None,
    state_names: Sequence[str] = (),
    action_names: Sequence[str] = (),
    feature_names: Sequence[str] = (),
) -> _core.TabularMdp:
    """Builds a TabularMdp from a dense transition tensor.

    transition: S x A x S, transition[s, a, s'] = P(s' | s, a).
    features: S x K (state features phi(s), the reward of being in s),
        S x A x K (phi(s, a)) or S x A x S x K (phi(s, a, s')).
    start: S, the start distribution.
    admissible: optional S x A booleans; by default every action whose row
        has positive mass. Only the nonzeros of admissible rows are stored.
    """
    T = np.asarray(transition, dtype=np.float64)
    if T.ndim != 3 or T.shape[0] != T.shape[2]:
        raise ValueError(f"transition must be S x A x S, got shape {T.shape}")
    S, A, _ = T.shape
    F = np.asarray(features, dtype=np.float64)
    if admissible is None:
        adm = T.sum(axis=2) > 0
    else:
        adm = np.asarray(admissible, dtype=bool)
        if adm.shape != (S, A):
            raise ValueError(f"admissible must be S x A = {(S, A)}, got {adm.shape}")
    row_state, row_action = np.nonzero(adm)  # sorted by state, then action
    rows = T[row_state, row_action, :]
    r_idx, nxt = np.nonzero(rows > 0)
    counts = np.bincount(r_idx, minlength=len(row_state))
    row_begin = np.concatenate(([0], np.cumsum(counts)))
    prob = rows[r_idx, nxt]
    if F.ndim == 2 and F.shape[0] == S:
        support, phi = "state", F
    elif F.ndim == 3 and F.shape[:2] == (S, A):
        support, phi = "state_action", F[row_state, row_action, :]
    elif F.ndim == 4 and F.shape[:3] == (S, A, S):
        support, phi = "transition", F[row_state[r_idx], row_action[r_idx], nxt, :]
    else:
        raise ValueError(f"features must be S x K, S x A x K or S x A x S x K with S={S}, A={A}; got {F.shape}")
    return _core.TabularMdp.from_successors(
        S, A, row_state.astype(np.int32), row_action.astype(np.int32), row_begin.astype(np.int32),
        nxt.astype(np.int32), prob, np.ascontiguousarray(phi), np.asarray(start, dtype=np.float64),
        support=support, discount=discount, horizon=horizon, state_names=list(state_names),
        action_names=list(action_names), feature_names=list(feature_names))


def sa_array(mdp: _core.TabularMdp, row_values: np.ndarray, fill: float = np.nan) -> np.ndarray:
    """Scatters per-row values into state-action arrays.

    row_values: rows (-> S x A) or rows x C (-> C x S x A, e.g. a finite-horizon
    log-policy's columns as time steps). Inadmissible pairs get `fill`.
    """
    v = np.asarray(row_values)
    rs, ra = mdp.row_state, mdp.row_action
    if v.shape[0] != mdp.num_rows:
        raise ValueError(f"need {mdp.num_rows} rows, got {v.shape[0]}")
    if v.ndim == 1:
        out = np.full((mdp.num_states, mdp.num_actions), fill, dtype=np.result_type(v, type(fill)))
        out[rs, ra] = v
        return out
    out = np.full((v.shape[1], mdp.num_states, mdp.num_actions), fill, dtype=np.result_type(v, type(fill)))
    out[:, rs, ra] = v.T
    return out


def dense_transitions(mdp: _core.TabularMdp) -> np.ndarray:
    """S x A x S transition tensor (zeros for inadmissible actions)."""
    indptr, indices, data = mdp.transitions
    out = np.zeros((mdp.num_states, mdp.num_actions, mdp.num_states))
    counts = np.diff(indptr)
    r = np.repeat(np.arange(mdp.num_rows), counts)
    out[mdp.row_state[r], mdp.row_action[r], indices] = data
    return out
