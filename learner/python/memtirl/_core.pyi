"""Type stubs of memtirl._core (generated with pybind11-stubgen from the built module; regenerate after changing learner/python/src)."""
"""
memtirl's tabular MDP solvers, IRL methods, metrics and problem generators (C++).
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['BusLocalFilter', 'Cancelled', 'FeatureSupport', 'FiniteHorizonSolution', 'GarnetParams', 'GridworldParams', 'HighwayParams', 'Ile', 'LearnResult', 'MatchedIle', 'ObjectworldParams', 'Problem', 'Progress', 'SoftValue', 'SolverError', 'TabularMdp', 'Trajectory', 'ValueFunction', 'Visitation', 'adjusted_rand_index', 'bus_local_only', 'bus_url_check', 'count_clusters', 'empirical_feature_counts', 'evaluate_policy', 'expected_value_difference', 'expert_policy', 'feature_counts', 'finite_horizon_optimal', 'forward_visitation', 'inverse_learning_error', 'learn', 'load_mdp', 'load_trajectories', 'make_garnet', 'make_gridworld', 'make_highway', 'make_objectworld', 'matched_inverse_learning_error', 'maxent_expected_features', 'mean_inverse_learning_error', 'method_description', 'method_names', 'normalized_mutual_information', 'onion_mdp', 'optimal_policy', 'pairwise_f_score', 'reachable_states', 'row_rewards', 'sample_demonstrations', 'save_trajectories', 'soft_occupancy', 'soft_value_iteration', 'soft_value_iteration_discounted', 'validate_trajectories', 'value_iteration', 'wire_check', 'wire_type_names']
class TabularMdp:
    """
    A tabular MDP with sparse
    transitions: CSR over admissible (state, action) rows, features phi(s, a, s')
    per nonzero, a start distribution, a discount and a default horizon.
    Build one with TabularMdp.from_successors, memtirl.mdp_from_dense,
    memtirl.load_mdp, memtirl.onion_mdp or a problem generator.
    """
    @staticmethod
    def from_successors(num_states: typing.SupportsInt | typing.SupportsIndex, num_actions: typing.SupportsInt | typing.SupportsIndex, row_state: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[m, 1]"], row_action: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[m, 1]"], row_begin: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[m, 1]"], next: typing.Annotated[numpy.typing.ArrayLike, numpy.int32, "[m, 1]"], prob: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], features: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], support: str = 'transition', discount: typing.SupportsFloat | typing.SupportsIndex = 0.99, horizon: typing.SupportsInt | typing.SupportsIndex = 50, state_names: collections.abc.Sequence[str] = [], action_names: collections.abc.Sequence[str] = [], feature_names: collections.abc.Sequence[str] = []) -> TabularMdp:
        """
        Builds an MDP from sparse successor lists.
        
        Rows are the admissible (state, action) pairs, sorted by state then action;
        the outcomes of row r are next[row_begin[r]:row_begin[r+1]] with
        probabilities prob[...] (summing to 1). ``features`` has one row per outcome
        (support="transition": phi(s, a, s')), per row ("state_action": phi(s, a)) or
        per state ("state": phi(s) of the row's source state, as in seals/imitation).
        A state without rows is absorbing with zero reward. Raises ValueError naming
        the first problem (sizes, ranges, order, probabilities).
        """
    def __repr__(self) -> str:
        ...
    def copy(self) -> TabularMdp:
        ...
    def row_of(self, state: typing.SupportsInt | typing.SupportsIndex, action: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        row of (state, action), or -1 when the action is not admissible
        """
    def validate(self) -> None:
        """
        raises ValueError when an invariant does not hold
        """
    @property
    def action_names(self) -> list[str]:
        ...
    @property
    def discount(self) -> float:
        """
        discount of the infinite-horizon solvers and the ILE; 1 = finite horizon
        """
    @discount.setter
    def discount(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def expected_phi(self) -> numpy.ndarray:
        """
        sum_s' P(s'|r) phi(r, s') per row (rows x K)
        """
    @property
    def feature_names(self) -> list[str]:
        ...
    @property
    def horizon(self) -> int:
        """
        default trajectory length in steps
        """
    @horizon.setter
    def horizon(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def num_actions(self) -> int:
        ...
    @property
    def num_features(self) -> int:
        ...
    @property
    def num_nonzeros(self) -> int:
        """
        outcomes over all rows
        """
    @property
    def num_rows(self) -> int:
        """
        admissible (state, action) pairs
        """
    @property
    def num_states(self) -> int:
        ...
    @property
    def phi(self) -> numpy.ndarray:
        """
        features per nonzero of P (nnz x K)
        """
    @property
    def row_action(self) -> numpy.ndarray:
        ...
    @property
    def row_state(self) -> numpy.ndarray:
        ...
    @property
    def start(self) -> numpy.ndarray:
        """
        start distribution (S); setting it checks that it is a distribution
        """
    @start.setter
    def start(self, arg1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> None:
        ...
    @property
    def state_names(self) -> list[str]:
        ...
    @property
    def state_row_begin(self) -> numpy.ndarray:
        """
        rows of state s are state_row_begin[s]:state_row_begin[s+1]
        """
    @property
    def transitions(self) -> tuple:
        """
        (indptr, indices, data) of P in CSR form, rows x S (scipy.sparse.csr_matrix order)
        """
class SoftValue:
    """
    Result of soft (maximum causal entropy) value iteration.
    """
    @property
    def V(self) -> numpy.ndarray:
        """
        finite horizon: S x (T+1), column t = V_t, V_T = 0; discounted: S x 1
        """
    @property
    def iterations(self) -> int:
        ...
    @property
    def log_policy(self) -> numpy.ndarray:
        """
        finite horizon: rows x T, column t = log pi_t(a|s) per row; discounted: rows x 1
        """
    @property
    def residual(self) -> float:
        ...
class Visitation:
    """
    Expected visitation counts summed over t = 0..T-1.
    """
    @property
    def features(self) -> numpy.ndarray:
        """
        K: expected feature counts
        """
    @property
    def row(self) -> numpy.ndarray:
        """
        rows: state-action occupancy
        """
    @property
    def state(self) -> numpy.ndarray:
        """
        S
        """
class ValueFunction:
    """
    Hard (optimal or policy) values.
    """
    @property
    def Q(self) -> numpy.ndarray:
        """
        rows
        """
    @property
    def V(self) -> numpy.ndarray:
        """
        S
        """
    @property
    def iterations(self) -> int:
        ...
    @property
    def policy(self) -> numpy.ndarray:
        """
        S actions (-1 where none is admissible)
        """
    @property
    def residual(self) -> float:
        ...
class FiniteHorizonSolution:
    """
    Optimal finite-horizon values and policies.
    """
    @property
    def Q(self) -> numpy.ndarray:
        """
        rows x T, column k-1 = Q with k steps to go
        """
    @property
    def V(self) -> numpy.ndarray:
        """
        S x (T+1), column k = value with k steps to go
        """
    @property
    def policy(self) -> numpy.ndarray:
        """
        T x S, row k-1 = greedy action with k steps to go
        """
class SolverError(RuntimeError):
    pass
class Cancelled(Exception):
    pass
class Trajectory:
    """
    A demonstration s_0 a_0 s_1 ... a_{T-1} s_T
    (len(states) = len(actions) + 1), or ending on an action whose outcome was not
    recorded (len(states) = len(actions)). label is for evaluation only; learners
    never read it.
    """
    def __init__(self, states: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], actions: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], label: typing.SupportsInt | typing.SupportsIndex = -1, id: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def actions(self) -> list[int]:
        ...
    @actions.setter
    def actions(self, arg0: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> None:
        ...
    @property
    def id(self) -> int:
        ...
    @id.setter
    def id(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def label(self) -> int:
        ...
    @label.setter
    def label(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def states(self) -> list[int]:
        ...
    @states.setter
    def states(self, arg0: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> None:
        ...
    @property
    def steps(self) -> int:
        ...
class Progress:
    """
    What a learning method reports once per iteration.
    """
    @property
    def clusters(self) -> int:
        ...
    @property
    def gradient_norm(self) -> float:
        ...
    @property
    def iteration(self) -> int:
        ...
    @property
    def objective(self) -> float:
        ...
    @property
    def progress(self) -> float:
        """
        0..1, an estimate
        """
class LearnResult:
    """
    The behaviours a method found.
    """
    @property
    def assignment(self) -> numpy.ndarray:
        """
        N: behaviour index of every demonstration
        """
    @property
    def demos(self) -> list[numpy.ndarray]:
        """
        per behaviour: indices of its demonstrations
        """
    @property
    def gradient_norm(self) -> float:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def method(self) -> str:
        ...
    @property
    def mixture(self) -> numpy.ndarray:
        """
        D mixture weights (sum 1)
        """
    @property
    def num_behaviours(self) -> int:
        ...
    @property
    def objective(self) -> float:
        """
        the method's own objective at the result
        """
    @property
    def policies(self) -> numpy.ndarray:
        """
        D x S int8: each behaviour's optimal action per state (-1 none)
        """
    @property
    def seconds(self) -> float:
        ...
    @property
    def weights(self) -> numpy.ndarray:
        """
        D x K reward weights, one row per behaviour
        """
class Ile:
    """
    Inverse learning error (paper, Metrics; docs/memtirl.md):
    ile / ile_pct over the states the true optimal policy reaches from the start
    support, ile_all / ile_all_pct over all states, ile_start the start-weighted
    scalar form (averaged over demonstrations: the expected value difference).
    """
    def __repr__(self) -> str:
        ...
    @property
    def ile(self) -> float:
        ...
    @property
    def ile_all(self) -> float:
        ...
    @property
    def ile_all_pct(self) -> float:
        ...
    @property
    def ile_pct(self) -> float:
        ...
    @property
    def ile_start(self) -> float:
        ...
    @property
    def num_states(self) -> int:
        ...
class MatchedIle:
    """
    ILE per true behaviour against its majority cluster.
    """
    @property
    def match(self) -> list[int]:
        """
        per true behaviour: its majority cluster, -1 if absent
        """
    @property
    def mean(self) -> Ile:
        ...
class Problem:
    """
    A generated benchmark: the MDP and each expert's true reward weights.
    """
    @property
    def behaviour_descriptions(self) -> list[str]:
        ...
    @property
    def behaviour_names(self) -> list[str]:
        ...
    @property
    def command(self) -> str:
        """
        the parameters that made it
        """
    @property
    def kind(self) -> str:
        ...
    @property
    def mdp(self) -> TabularMdp:
        ...
    @property
    def weights(self) -> numpy.ndarray:
        """
        E x K: one row of true reward weights per expert
        """
class FeatureSupport:
    """
    Members:
    
      STATE
    
      STATE_ACTION
    """
    STATE: typing.ClassVar[FeatureSupport]
    STATE_ACTION: typing.ClassVar[FeatureSupport]
    __members__: typing.ClassVar[dict[str, FeatureSupport]]
    @typing.overload
    def __eq__(self, other: FeatureSupport) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FeatureSupport) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class GridworldParams:
    """
    Choi & Kim 2012's multi-reward GridWorld.
    """
    def __init__(self) -> None:
        ...
    @property
    def block(self) -> int:
        ...
    @block.setter
    def block(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def discount(self) -> float:
        ...
    @discount.setter
    def discount(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def experts(self) -> int:
        ...
    @experts.setter
    def experts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def horizon(self) -> int:
        ...
    @horizon.setter
    def horizon(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def nonzero(self) -> int:
        ...
    @nonzero.setter
    def nonzero(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def size(self) -> int:
        ...
    @size.setter
    def size(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def slip(self) -> float:
        ...
    @slip.setter
    def slip(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class HighwayParams:
    """
    Choi & Kim 2012's highway (highway3.m).
    """
    def __init__(self) -> None:
        ...
    @property
    def appear(self) -> list[float]:
        ...
    @appear.setter
    def appear(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def car_size(self) -> int:
        ...
    @car_size.setter
    def car_size(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def cells(self) -> int:
        ...
    @cells.setter
    def cells(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def discount(self) -> float:
        ...
    @discount.setter
    def discount(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drivers(self) -> list[str]:
        ...
    @drivers.setter
    def drivers(self, arg0: collections.abc.Sequence[str]) -> None:
        ...
    @property
    def horizon(self) -> int:
        ...
    @horizon.setter
    def horizon(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def lane_success(self) -> float:
        ...
    @lane_success.setter
    def lane_success(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lanes(self) -> int:
        ...
    @lanes.setter
    def lanes(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def speed_success(self) -> float:
        ...
    @speed_success.setter
    def speed_success(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ObjectworldParams:
    """
    Levine, Popovic & Koltun 2011's ObjectWorld.
    """
    continuous: bool
    reward_model: str
    def __init__(self) -> None:
        ...
    @property
    def determinism(self) -> float:
        ...
    @determinism.setter
    def determinism(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def discount(self) -> float:
        ...
    @discount.setter
    def discount(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def experts(self) -> int:
        ...
    @experts.setter
    def experts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def horizon(self) -> int:
        ...
    @horizon.setter
    def horizon(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def inner_colours(self) -> int:
        ...
    @inner_colours.setter
    def inner_colours(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def nonzero(self) -> int:
        ...
    @nonzero.setter
    def nonzero(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def outer_colours(self) -> int:
        ...
    @outer_colours.setter
    def outer_colours(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def placement(self) -> float:
        ...
    @placement.setter
    def placement(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def size(self) -> int:
        ...
    @size.setter
    def size(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class GarnetParams:
    """
    Random Garnet MDPs (Archibald, McKinnon & Thomas 1995).
    """
    feature_type: str
    start: str
    support: FeatureSupport
    def __init__(self) -> None:
        ...
    @property
    def actions(self) -> int:
        ...
    @actions.setter
    def actions(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def branching(self) -> int:
        ...
    @branching.setter
    def branching(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def discount(self) -> float:
        ...
    @discount.setter
    def discount(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def experts(self) -> int:
        ...
    @experts.setter
    def experts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def features(self) -> int:
        ...
    @features.setter
    def features(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def horizon(self) -> int:
        ...
    @horizon.setter
    def horizon(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def nonzero(self) -> int:
        ...
    @nonzero.setter
    def nonzero(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def states(self) -> int:
        ...
    @states.setter
    def states(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class BusLocalFilter:
    """
    The local-only socket filter of docs/security.md.
    """
    @property
    def dropped(self) -> int:
        """
        datagrams dropped since the filter was attached (also buffer overflows)
        """
    @property
    def num_sockets(self) -> int:
        ...
def adjusted_rand_index(truth: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], predicted: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> float:
    """
    Adjusted Rand index (Hubert & Arabie).
    """
def bus_local_only(url: str) -> BusLocalFilter:
    """
    Attaches the kernel filter that drops datagrams from other hosts to this process's LCM
    receive socket(s) of `url` (call after the first subscribe).
    """
def bus_url_check(url: str, multi_host: bool = False) -> None:
    """
    Raises ValueError for a udpm URL whose ttl is above 0 (unless multi_host) or not a number.
    """
def count_clusters(assignment: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> int:
    """
    Number of distinct values.
    """
def empirical_feature_counts(mdp: TabularMdp, demos: collections.abc.Sequence[Trajectory]) -> numpy.ndarray:
    """
    Mean feature counts of a set of demonstrations.
    """
def evaluate_policy(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], policy: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> numpy.ndarray:
    """
    Exact value of a deterministic policy (one action per state) by a sparse LU solve.
    """
def expected_value_difference(mdp: TabularMdp, true_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], labels: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], learned_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], assignment: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> float:
    """
    EVD (Choi & Kim 2012): the mean over demonstrations of sum_s start(s) (V*(s) - V^L(s))
    under the true reward, i.e. mean_inverse_learning_error(...).ile_start.
    """
def expert_policy(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], model: str = 'hard') -> tuple[numpy.ndarray, numpy.typing.NDArray[numpy.int32], bool]:
    """
    An expert's policy for reward `theta`: (probability per row x C, optimal action C x S,
    deterministic). model: "hard", "eps:E" or "boltzmann:B"; C = 1 when mdp.discount < 1,
    else mdp.horizon (column t acts at time t).
    """
def feature_counts(mdp: TabularMdp, demo: Trajectory) -> numpy.ndarray:
    """
    f(y) = sum_t phi(s_t, a_t, s_{t+1}).
    """
def finite_horizon_optimal(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], steps: typing.SupportsInt | typing.SupportsIndex | None = None, discount: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> FiniteHorizonSolution:
    """
    Backward induction over `steps` steps (default mdp.horizon).
    """
def forward_visitation(mdp: TabularMdp, log_policy: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None, steps: typing.SupportsInt | typing.SupportsIndex | None = None) -> Visitation:
    """
    Forward pass of a stochastic policy (log-probabilities per row; one column = stationary,
    else column t acts at time t) from `start` (default mdp.start) for `steps` steps.
    """
def inverse_learning_error(mdp: TabularMdp, theta_true: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], theta_learned: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> Ile:
    """
    ILE of one (true, learned) reward pair: values of both optimal policies under the true reward.
    """
def learn(method: str, mdp: TabularMdp, demos: collections.abc.Sequence[Trajectory], *, seed: typing.SupportsInt | typing.SupportsIndex = 1, max_clusters: typing.SupportsInt | typing.SupportsIndex = 6, max_iterations: typing.SupportsInt | typing.SupportsIndex = 0, progress: typing.Any = None, **kwargs) -> LearnResult:
    """
    Runs a learning method ("maxent", "memtirl", "emmlirl", "dpmbirl") on unlabeled
    demonstrations. Method parameters are keyword arguments (numbers or bools; see
    method_description(name)); an unknown one is a ValueError. The GIL is released
    while it runs; Ctrl-C raises KeyboardInterrupt within one iteration. `progress`
    is called with a Progress each iteration; returning False raises Cancelled.
    """
def load_mdp(path: str) -> TabularMdp:
    """
    Reads a memtirl-mdp JSON file (docs/mdp.md).
    """
def load_trajectories(path: str, mdp: TabularMdp = None) -> list[Trajectory]:
    """
    Reads a memtirl trajectory file; with `mdp`, validates every step (errors name file and line).
    """
def make_garnet(params: GarnetParams) -> Problem:
    ...
def make_gridworld(params: GridworldParams) -> Problem:
    ...
def make_highway(params: HighwayParams) -> Problem:
    ...
def make_objectworld(params: ObjectworldParams) -> Problem:
    ...
def matched_inverse_learning_error(mdp: TabularMdp, true_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], labels: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], learned_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], assignment: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> MatchedIle:
    """
    Matched ILE: each true behaviour scored once against the cluster holding most of its
    demonstrations, averaged over behaviours.
    """
def maxent_expected_features(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], steps: typing.SupportsInt | typing.SupportsIndex | None = None, start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray]:
    """
    Trajectory-level MaxEnt (Ziebart 2008) over `steps` steps: returns (expected features
    sum_s w(s) E[f | s0 = s], expected count per nonzero of P, log Z(s) per state).
    """
def mean_inverse_learning_error(mdp: TabularMdp, true_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], labels: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], learned_thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], assignment: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> Ile:
    """
    Mean ILE over demonstrations: demonstration i has true reward true_thetas[labels[i]] and
    learned reward learned_thetas[assignment[i]].
    """
def method_description(name: str) -> str:
    """
    One line: what the method does and its parameter keys.
    """
def method_names() -> list[str]:
    """
    Names of every learning method, in registry order.
    """
def normalized_mutual_information(truth: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], predicted: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> float:
    """
    NMI with the arithmetic-mean normalisation (natural logs).
    """
def onion_mdp(start: typing.Any = 'conveyor-empty-list', discount: typing.SupportsFloat | typing.SupportsIndex = 0.99, horizon: typing.SupportsInt | typing.SupportsIndex = 50) -> TabularMdp:
    """
    The onion-sorting MDP (126 states, 7 actions, 8 features) with the start distribution of
    start mode (name or number: single, conveyor-empty-list, conveyor, uniform; docs/mdp.md).
    """
def optimal_policy(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> ValueFunction:
    """
    The optimal deterministic policy with exact values (value then policy iteration, UMFPACK);
    with mdp.discount = 1, backward induction over mdp.horizon (first step's policy).
    """
def pairwise_f_score(truth: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], predicted: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> float:
    """
    Pairwise clustering F-score (Choi & Kim 2012).
    """
def reachable_states(mdp: TabularMdp, policy: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> list[int]:
    """
    States a deterministic policy reaches with positive probability from the start support.
    """
def row_rewards(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> numpy.ndarray:
    """
    theta . expected_phi(r) for every row.
    """
def sample_demonstrations(mdp: TabularMdp, thetas: collections.abc.Sequence[typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]], n: typing.SupportsInt | typing.SupportsIndex, steps: typing.SupportsInt | typing.SupportsIndex | None = None, seed: typing.SupportsInt | typing.SupportsIndex = 1, models: str = 'hard') -> list[Trajectory]:
    """
    n demonstrations from experts with true rewards `thetas` (behaviour b gives n/B of them,
    label = b), shuffled; `models` as memtirl-experiment --expert ("hard", "eps:0.1",
    "0=hard,1=boltzmann:20").
    """
def save_trajectories(path: str, demos: collections.abc.Sequence[Trajectory]) -> None:
    ...
def soft_occupancy(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], steps: typing.SupportsInt | typing.SupportsIndex | None = None, discount: typing.SupportsFloat | typing.SupportsIndex = 1.0, start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None) -> tuple[SoftValue, Visitation]:
    """
    One MaxEnt pass: finite-horizon soft value iteration, then the forward pass of its policy.
    Returns (SoftValue, Visitation).
    """
def soft_value_iteration(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], steps: typing.SupportsInt | typing.SupportsIndex | None = None, discount: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> SoftValue:
    """
    Finite-horizon soft value iteration over `steps` (default mdp.horizon) steps:
    Q_t = r + discount P V_{t+1}, V_t = logsumexp_a Q_t, log pi_t = Q_t - V_t.
    """
def soft_value_iteration_discounted(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, max_iterations: typing.SupportsInt | typing.SupportsIndex = 1000000) -> SoftValue:
    """
    Infinite-horizon discounted soft value iteration (mdp.discount < 1) to sup-norm `tolerance`.
    """
def validate_trajectories(mdp: TabularMdp, demos: collections.abc.Sequence[Trajectory]) -> None:
    """
    Raises ValueError naming the first bad demonstration and step.
    """
def value_iteration(mdp: TabularMdp, theta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, max_iterations: typing.SupportsInt | typing.SupportsIndex = 1000000) -> ValueFunction:
    """
    Discounted hard value iteration (mdp.discount < 1).
    """
def wire_check(type_name: str, data: bytes) -> tuple:
    """
    Checks an LCM encoding (trailer already stripped) against type `type_name` ("learner_status_t"
    or "memtirl.learner_status_t"): returns ("ok", "") or (reason, message naming field and byte).
    """
def wire_type_names() -> list[str]:
    """
    Every message type the wire checks know.
    """
