"""memtirl: exact tabular (multi-task) inverse RL from Python.

The solvers, learning methods (maxent, memtirl, emmlirl, dpmbirl), metrics and
benchmark generators of memtirl's C++ learner (memtirl._core), numpy in and
out. Submodules: memtirl.dense (dense <-> sparse MDPs), memtirl.bus (signed
LCM messages for the memtirl bus), memtirl.bridge (seals/imitation),
memtirl.msg (the LCM types). See docs/python.md.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Optional, Sequence, Union

from ._core import *  # noqa: F401,F403
from ._core import (Cancelled, GarnetParams, GridworldParams, HighwayParams, LearnResult,
                    ObjectworldParams, Problem, Progress, SolverError, TabularMdp, Trajectory)
from . import _core
from .dense import dense_transitions, mdp_from_dense, sa_array  # noqa: F401

__version__ = "0.1.0"

DemoLike = Union[Trajectory, Sequence[Sequence[int]]]

# Parameters that take names on the Python side; the C++ registry reads numbers.
_NAMED_PARAMS = {
    "likelihood": {"causal": 0, "trajectory": 1},
    "selection": {"lambda": 0, "evidence": 1},
}


def as_trajectories(demos: Iterable[DemoLike]) -> list:
    """Trajectory objects from Trajectory objects or (states, actions[, label]) pairs."""
    out = []
    for i, d in enumerate(demos):
        if isinstance(d, Trajectory):
            out.append(d)
            continue
        if len(d) not in (2, 3):
            raise ValueError(f"demonstration {i}: expected a Trajectory or (states, actions[, label])")
        label = int(d[2]) if len(d) == 3 else -1
        out.append(Trajectory([int(s) for s in d[0]], [int(a) for a in d[1]], label=label, id=i))
    return out


def learn(method: str, mdp: TabularMdp, demos: Iterable[DemoLike], *, seed: int = 1,
          max_clusters: int = 6, max_iterations: int = 0,
          progress: Optional[Callable[[Progress], Optional[bool]]] = None, **params: Any) -> LearnResult:
    """Runs a learning method on unlabeled demonstrations (see _core.learn).

    `params` are the method's parameters (method_description(method) lists
    them); memtirl's likelihood and selection may be given by name
    ("causal"/"trajectory", "lambda"/"evidence").
    """
    numeric = {}
    for k, v in params.items():
        if isinstance(v, str):
            names = _NAMED_PARAMS.get(k)
            if names is None or v not in names:
                raise ValueError(f"parameter {k}={v!r}: expected a number" +
                                 (f" or one of {sorted(names)}" if names else ""))
            v = names[v]
        numeric[k] = v
    return _core.learn(method, mdp, as_trajectories(demos), seed=seed, max_clusters=max_clusters,
                       max_iterations=max_iterations, progress=progress, **numeric)


def _generate(make, params_cls, kwargs):
    p = params_cls()
    for k, v in kwargs.items():
        if not hasattr(p, k):
            raise TypeError(f"{params_cls.__name__} has no parameter {k!r}")
        setattr(p, k, v)
    return make(p)


def gridworld(**kwargs: Any) -> Problem:
    """Choi & Kim 2012's multi-reward GridWorld; keywords as GridworldParams."""
    return _generate(_core.make_gridworld, GridworldParams, kwargs)


def highway(**kwargs: Any) -> Problem:
    """Choi & Kim 2012's highway; keywords as HighwayParams."""
    return _generate(_core.make_highway, HighwayParams, kwargs)


def objectworld(**kwargs: Any) -> Problem:
    """Levine et al. 2011's ObjectWorld; keywords as ObjectworldParams."""
    return _generate(_core.make_objectworld, ObjectworldParams, kwargs)


def garnet(**kwargs: Any) -> Problem:
    """Random Garnet MDPs; keywords as GarnetParams."""
    return _generate(_core.make_garnet, GarnetParams, kwargs)
