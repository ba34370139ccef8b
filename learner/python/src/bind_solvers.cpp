// The exact solvers of solvers.hpp. Every solve runs with the GIL released
// (inputs are converted to Eigen before, results moved into numpy after), so
// Python threads can solve in parallel; a single solve is bounded by its
// iteration limit and is not interrupted by Ctrl-C (learn() is).
#include <optional>
#include <vector>

#include "common.hpp"
#include "memtirl/learner/solvers.hpp"

namespace memtirl::python {

namespace {

using namespace learner;

struct PySoftValue {
    py::array V, log_policy;
    int iterations = 0;
    double residual = 0.0;
};

struct PyVisitation {
    py::array state, row, features;
};

struct PyValueFunction {
    py::array V, Q, policy;
    int iterations = 0;
    double residual = 0.0;
};

struct PyFiniteHorizon {
    py::array V, Q, policy;
};

py::array policy_array(const Policy &p)
{
    py::array_t<int32_t> out(static_cast<py::ssize_t>(p.size()));
    std::copy(p.begin(), p.end(), out.mutable_data());
    return std::move(out);
}

Policy policy_from(const py::array_t<int64_t, py::array::c_style | py::array::forcecast> &a, const TabularMdp &mdp)
{
    if (a.ndim() != 1 || a.shape(0) != mdp.num_states)
        throw py::value_error("policy must have num_states = " + std::to_string(mdp.num_states) + " entries");
    Policy p(a.data(), a.data() + a.shape(0));
    return p;
}

PySoftValue soft_value(SoftValueResult &&r)
{
    return {to_numpy(std::move(r.V)), to_numpy(std::move(r.log_policy)), r.iterations, r.residual};
}

PyValueFunction value_function(ValueFunction &&v)
{
    return {to_numpy(std::move(v.V)), to_numpy(std::move(v.Q)), policy_array(v.policy), v.iterations, v.residual};
}

int steps_or_horizon(std::optional<int> steps, const TabularMdp &mdp)
{
    int t = steps ? *steps : mdp.horizon;
    if (t < 1)
        throw py::value_error("steps must be at least 1, got " + std::to_string(t));
    return t;
}

Eigen::VectorXd start_or_default(std::optional<Eigen::VectorXd> start, const TabularMdp &mdp)
{
    if (!start)
        return mdp.start;
    if (start->size() != mdp.num_states)
        throw py::value_error("start must have num_states = " + std::to_string(mdp.num_states) + " entries");
    return *start;
}

PyVisitation visitation(Visitation &&v)
{
    return {to_numpy(std::move(v.state)), to_numpy(std::move(v.row)), to_numpy(std::move(v.features))};
}

void bind_result_types(py::module_ &m)
{
    py::class_<PySoftValue>(m, "SoftValue", "Result of soft (maximum causal entropy) value iteration.")
        .def_readonly("V", &PySoftValue::V, "finite horizon: S x (T+1), column t = V_t, V_T = 0; discounted: S x 1")
        .def_readonly("log_policy", &PySoftValue::log_policy,
                      "finite horizon: rows x T, column t = log pi_t(a|s) per row; discounted: rows x 1")
        .def_readonly("iterations", &PySoftValue::iterations)
        .def_readonly("residual", &PySoftValue::residual);
    py::class_<PyVisitation>(m, "Visitation", "Expected visitation counts summed over t = 0..T-1.")
        .def_readonly("state", &PyVisitation::state, "S")
        .def_readonly("row", &PyVisitation::row, "rows: state-action occupancy")
        .def_readonly("features", &PyVisitation::features, "K: expected feature counts");
    py::class_<PyValueFunction>(m, "ValueFunction", "Hard (optimal or policy) values.")
        .def_readonly("V", &PyValueFunction::V, "S")
        .def_readonly("Q", &PyValueFunction::Q, "rows")
        .def_readonly("policy", &PyValueFunction::policy, "S actions (-1 where none is admissible)")
        .def_readonly("iterations", &PyValueFunction::iterations)
        .def_readonly("residual", &PyValueFunction::residual);
    py::class_<PyFiniteHorizon>(m, "FiniteHorizonSolution", "Optimal finite-horizon values and policies.")
        .def_readonly("V", &PyFiniteHorizon::V, "S x (T+1), column k = value with k steps to go")
        .def_readonly("Q", &PyFiniteHorizon::Q, "rows x T, column k-1 = Q with k steps to go")
        .def_readonly("policy", &PyFiniteHorizon::policy, "T x S, row k-1 = greedy action with k steps to go");
}

/** Hard (optimal) values and policies. */
void bind_hard_solvers(py::module_ &m)
{
    m.def("value_iteration",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, double tolerance, int max_iterations) {
              Expected<ValueFunction> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::value_iteration(mdp, theta, tolerance, max_iterations);
              }();
              return value_function(take(std::move(r)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("tolerance") = 1e-10, py::arg("max_iterations") = 1000000,
          "Discounted hard value iteration (mdp.discount < 1).");
    m.def("optimal_policy",
          [](const TabularMdp &mdp, Eigen::VectorXd theta) {
              Expected<ValueFunction> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::optimal_policy(mdp, theta);
              }();
              return value_function(take(std::move(r)));
          },
          py::arg("mdp"), py::arg("theta"),
          "The optimal deterministic policy with exact values (value then policy iteration, UMFPACK);\n"
          "with mdp.discount = 1, backward induction over mdp.horizon (first step's policy).");
    m.def("finite_horizon_optimal",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, std::optional<int> steps, double discount) {
              int T = steps_or_horizon(steps, mdp);
              Expected<FiniteHorizonSolution> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::finite_horizon_optimal(mdp, theta, T, discount);
              }();
              FiniteHorizonSolution s = take(std::move(r));
              py::array_t<int32_t> pol({static_cast<py::ssize_t>(T), static_cast<py::ssize_t>(mdp.num_states)});
              auto w = pol.mutable_unchecked<2>();
              for (int k = 0; k < T; ++k)
                  for (int st = 0; st < mdp.num_states; ++st)
                      w(k, st) = s.policy[k][st];
              return PyFiniteHorizon{to_numpy(std::move(s.V)), to_numpy(std::move(s.Q)), std::move(pol)};
          },
          py::arg("mdp"), py::arg("theta"), py::arg("steps") = py::none(), py::arg("discount") = 1.0,
          "Backward induction over `steps` steps (default mdp.horizon).");
    m.def("evaluate_policy",
          [](const TabularMdp &mdp, Eigen::VectorXd theta,
             py::array_t<int64_t, py::array::c_style | py::array::forcecast> policy) {
              Policy p = policy_from(policy, mdp);
              Expected<Eigen::VectorXd> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::evaluate_policy(mdp, theta, p);
              }();
              return to_numpy(take(std::move(r)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("policy"),
          "Exact value of a deterministic policy (one action per state) by a sparse LU solve.");
}

} // namespace

void bind_solvers(py::module_ &m)
{
    bind_result_types(m);
    bind_hard_solvers(m);
    m.def("row_rewards", [](const TabularMdp &mdp, Eigen::VectorXd theta) {
        check(check_theta(mdp, theta));
        return to_numpy(row_rewards(mdp, theta));
    }, py::arg("mdp"), py::arg("theta"), "theta . expected_phi(r) for every row.");

    m.def("soft_value_iteration",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, std::optional<int> steps, double discount) {
              int T = steps_or_horizon(steps, mdp);
              Expected<SoftValueResult> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::soft_value_iteration(mdp, theta, T, discount);
              }();
              return soft_value(take(std::move(r)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("steps") = py::none(), py::arg("discount") = 1.0,
          "Finite-horizon soft value iteration over `steps` (default mdp.horizon) steps:\n"
          "Q_t = r + discount P V_{t+1}, V_t = logsumexp_a Q_t, log pi_t = Q_t - V_t.");
    m.def("soft_value_iteration_discounted",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, double tolerance, int max_iterations) {
              Expected<SoftValueResult> r = [&] {
                  py::gil_scoped_release nogil;
                  return learner::soft_value_iteration_discounted(mdp, theta, tolerance, max_iterations);
              }();
              return soft_value(take(std::move(r)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("tolerance") = 1e-10, py::arg("max_iterations") = 1000000,
          "Infinite-horizon discounted soft value iteration (mdp.discount < 1) to sup-norm `tolerance`.");
    m.def("forward_visitation",
          [](const TabularMdp &mdp, Eigen::MatrixXd log_policy, std::optional<Eigen::VectorXd> start,
             std::optional<int> steps) {
              Eigen::VectorXd s0 = start_or_default(std::move(start), mdp);
              int T = steps_or_horizon(steps, mdp);
              Expected<Visitation> v = [&] {
                  py::gil_scoped_release nogil;
                  return learner::forward_visitation(mdp, log_policy, s0, T);
              }();
              return visitation(take(std::move(v)));
          },
          py::arg("mdp"), py::arg("log_policy"), py::arg("start") = py::none(), py::arg("steps") = py::none(),
          "Forward pass of a stochastic policy (log-probabilities per row; one column = stationary,\n"
          "else column t acts at time t) from `start` (default mdp.start) for `steps` steps.");
    m.def("soft_occupancy",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, std::optional<int> steps, double discount,
             std::optional<Eigen::VectorXd> start) {
              Eigen::VectorXd s0 = start_or_default(std::move(start), mdp);
              int T = steps_or_horizon(steps, mdp);
              std::optional<Status> err;
              SoftValueResult sv;
              Visitation vis;
              {
                  py::gil_scoped_release nogil;
                  Expected<SoftValueResult> r = learner::soft_value_iteration(mdp, theta, T, discount);
                  if (!r) {
                      err = r.status();
                  } else {
                      sv = std::move(*r);
                      Expected<Visitation> v = learner::forward_visitation(mdp, sv.log_policy, s0, T);
                      if (!v)
                          err = v.status();
                      else
                          vis = std::move(*v);
                  }
              }
              if (err)
                  raise_status(*err);
              return py::make_tuple(soft_value(std::move(sv)), visitation(std::move(vis)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("steps") = py::none(), py::arg("discount") = 1.0,
          py::arg("start") = py::none(),
          "One MaxEnt pass: finite-horizon soft value iteration, then the forward pass of its policy.\n"
          "Returns (SoftValue, Visitation).");
    m.def("maxent_expected_features",
          [](const TabularMdp &mdp, Eigen::VectorXd theta, std::optional<int> steps,
             std::optional<Eigen::VectorXd> start) {
              Eigen::VectorXd w = start_or_default(std::move(start), mdp);
              int T = steps_or_horizon(steps, mdp);
              std::optional<Status> err;
              Eigen::VectorXd f, counts, logz(mdp.num_states);
              {
                  py::gil_scoped_release nogil;
                  TrajectoryMaxEnt me(mdp);
                  Status st = me.backward(theta, T);
                  if (!st) {
                      err = st;
                  } else {
                      f = me.expected_features(w, T, &counts);
                      for (int s = 0; s < mdp.num_states; ++s)
                          logz[s] = me.log_partition(s, T);
                  }
              }
              if (err)
                  raise_status(*err);
              return py::make_tuple(to_numpy(std::move(f)), to_numpy(std::move(counts)), to_numpy(std::move(logz)));
          },
          py::arg("mdp"), py::arg("theta"), py::arg("steps") = py::none(), py::arg("start") = py::none(),
          "Trajectory-level MaxEnt (Ziebart 2008) over `steps` steps: returns (expected features\n"
          "sum_s w(s) E[f | s0 = s], expected count per nonzero of P, log Z(s) per state).");
}

} // namespace memtirl::python
