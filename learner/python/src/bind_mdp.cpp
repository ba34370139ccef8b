// TabularMdp from numpy arrays, from a memtirl-mdp file, or the onion MDP;
// its arrays back as numpy. Construction goes through the learner's own
// mdp_from_file(), so arrays from Python meet exactly the checks a file does.
#include <cstdint>
#include <vector>

#include "common.hpp"
#include "memtirl/mdp_file.h"
#include "memtirl/onion_mdp.h"

namespace memtirl::python {

[[noreturn]] void raise_status(const Status &st)
{
    switch (st.code()) {
    case ErrorCode::kInvalidArgument:
        throw py::value_error(st.message());
    case ErrorCode::kIo:
        PyErr_SetString(PyExc_OSError, st.message().c_str());
        throw py::error_already_set();
    case ErrorCode::kCancelled:
        // A cancelled run was cancelled by Ctrl-C (or a progress callback's
        // exception, which is already set and takes precedence).
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_KeyboardInterrupt, st.message().c_str());
        throw py::error_already_set();
    default:
        throw SolverError(st.message());
    }
}

namespace {

std::vector<char *> name_table(const std::vector<std::string> &names, size_t want, const char *what)
{
    if (names.empty())
        return {};
    if (names.size() != want)
        throw py::value_error(std::string(what) + " has " + std::to_string(names.size()) +
                              " entries, expected " + std::to_string(want));
    std::vector<char *> out;
    for (const std::string &n : names)
        out.push_back(const_cast<char *>(n.c_str()));
    return out;
}

} // namespace

TabularMdp mdp_from_successors(const SuccessorArrays &a)
{
    const long R = a.row_state.size();
    if (a.num_states <= 0 || a.num_actions <= 0)
        throw py::value_error("num_states and num_actions must be positive");
    if (a.row_action.size() != R || a.row_begin.size() != R + 1)
        throw py::value_error("row_state and row_action need one entry per row and row_begin rows + 1 (" +
                              std::to_string(R + 1) + "), got " + std::to_string(a.row_action.size()) +
                              " and " + std::to_string(a.row_begin.size()));
    const long O = a.next.size();
    if (a.prob.size() != O)
        throw py::value_error("next and prob must have the same length");
    if (R > 0 && (a.row_begin[0] != 0 || a.row_begin[R] != O))
        throw py::value_error("row_begin must start at 0 and end at len(next) = " + std::to_string(O));
    if (a.start.size() != a.num_states)
        throw py::value_error("start must have num_states = " + std::to_string(a.num_states) + " entries");
    const long K = a.phi.cols();
    if (K <= 0)
        throw py::value_error("features must have at least one column");
    long want = a.support == "transition" ? O : a.support == "state_action" ? R : a.support == "state" ? a.num_states : -1;
    if (want < 0)
        throw py::value_error("feature support must be 'transition', 'state_action' or 'state', got '" +
                              a.support + "'");
    if (a.phi.rows() != want)
        throw py::value_error("features for support '" + a.support + "' must have " + std::to_string(want) +
                              " rows, got " + std::to_string(a.phi.rows()));
    std::vector<mdp_file_row_t> rows(R);
    for (long r = 0; r < R; ++r) {
        long b = a.row_begin[r], e = a.row_begin[r + 1];
        if (e < b)
            throw py::value_error("row_begin must not decrease (row " + std::to_string(r) + ")");
        if (a.support == "state" && (a.row_state[r] < 0 || a.row_state[r] >= a.num_states))
            throw py::value_error("row " + std::to_string(r) + ": state out of range");
        rows[r] = {a.row_state[r], a.row_action[r], static_cast<int32_t>(b), static_cast<int32_t>(e - b)};
    }
    std::vector<double> phi(static_cast<size_t>(O * K));
    for (long r = 0; r < R; ++r)
        for (long o = a.row_begin[r]; o < a.row_begin[r + 1]; ++o) {
            long src = a.support == "transition" ? o : a.support == "state_action" ? r : a.row_state[r];
            for (long k = 0; k < K; ++k)
                phi[o * K + k] = a.phi(src, k);
        }
    std::vector<int32_t> next(a.next.data(), a.next.data() + O);
    std::vector<double> prob(a.prob.data(), a.prob.data() + O);
    std::vector<double> start(a.start.data(), a.start.data() + a.num_states);
    std::vector<char *> sn = name_table(a.state_names, a.num_states, "state_names");
    std::vector<char *> an = name_table(a.action_names, a.num_actions, "action_names");
    std::vector<char *> fn = name_table(a.feature_names, K, "feature_names");
    mdp_file_t f{};
    f.num_states = a.num_states;
    f.num_actions = a.num_actions;
    f.num_features = static_cast<int32_t>(K);
    f.discount = a.discount;
    f.horizon = a.horizon;
    f.start = start.data();
    f.num_rows = static_cast<int32_t>(R);
    f.rows = rows.data();
    f.num_outcomes = static_cast<int32_t>(O);
    f.outcome_next = next.data();
    f.outcome_prob = prob.data();
    f.outcome_phi = phi.data();
    f.state_names = sn.empty() ? nullptr : sn.data();
    f.action_names = an.empty() ? nullptr : an.data();
    f.feature_names = fn.empty() ? nullptr : fn.data();
    return take(learner::mdp_from_file(f));
}

namespace {

template <class V>
py::array int_array(const V &v)
{
    py::array_t<int32_t> out(static_cast<py::ssize_t>(v.size()));
    auto w = out.mutable_unchecked<1>();
    for (size_t i = 0; i < v.size(); ++i)
        w(static_cast<py::ssize_t>(i)) = static_cast<int32_t>(v[i]);
    return std::move(out);
}

py::tuple transitions(const TabularMdp &m)
{
    const auto &P = m.P;
    const int R = static_cast<int>(P.rows());
    py::array_t<int32_t> indptr(R + 1), indices(P.nonZeros());
    py::array_t<double> data(P.nonZeros());
    std::copy(P.outerIndexPtr(), P.outerIndexPtr() + R + 1, indptr.mutable_data());
    std::copy(P.innerIndexPtr(), P.innerIndexPtr() + P.nonZeros(), indices.mutable_data());
    std::copy(P.valuePtr(), P.valuePtr() + P.nonZeros(), data.mutable_data());
    return py::make_tuple(indptr, indices, data);
}

const char *kFromSuccessorsDoc = R"(Builds an MDP from sparse successor lists.

Rows are the admissible (state, action) pairs, sorted by state then action;
the outcomes of row r are next[row_begin[r]:row_begin[r+1]] with
probabilities prob[...] (summing to 1). ``features`` has one row per outcome
(support="transition": phi(s, a, s')), per row ("state_action": phi(s, a)) or
per state ("state": phi(s) of the row's source state, as in seals/imitation).
A state without rows is absorbing with zero reward. Raises ValueError naming
the first problem (sizes, ranges, order, probabilities).)";

} // namespace

void bind_mdp(py::module_ &m)
{
    py::class_<TabularMdp, std::shared_ptr<TabularMdp>> c(m, "TabularMdp", R"(A tabular MDP with sparse
transitions: CSR over admissible (state, action) rows, features phi(s, a, s')
per nonzero, a start distribution, a discount and a default horizon.
Build one with TabularMdp.from_successors, memtirl.mdp_from_dense,
memtirl.load_mdp, memtirl.onion_mdp or a problem generator.)");
    c.def_static(
         "from_successors",
         [](int num_states, int num_actions, Eigen::VectorXi row_state, Eigen::VectorXi row_action,
            Eigen::VectorXi row_begin, Eigen::VectorXi next, Eigen::VectorXd prob, Eigen::MatrixXd features,
            Eigen::VectorXd start, const std::string &support, double discount, int horizon,
            std::vector<std::string> state_names, std::vector<std::string> action_names,
            std::vector<std::string> feature_names) {
             SuccessorArrays a{num_states, num_actions, discount, horizon, std::move(row_state),
                               std::move(row_action), std::move(row_begin), std::move(next), std::move(prob),
                               std::move(start), std::move(features), support, std::move(state_names),
                               std::move(action_names), std::move(feature_names)};
             return std::make_shared<TabularMdp>(mdp_from_successors(a));
         },
         py::arg("num_states"), py::arg("num_actions"), py::arg("row_state"), py::arg("row_action"),
         py::arg("row_begin"), py::arg("next"), py::arg("prob"), py::arg("features"), py::arg("start"),
         py::arg("support") = "transition", py::arg("discount") = 0.99, py::arg("horizon") = 50,
         py::arg("state_names") = std::vector<std::string>{}, py::arg("action_names") = std::vector<std::string>{},
         py::arg("feature_names") = std::vector<std::string>{}, kFromSuccessorsDoc)
        .def_readonly("num_states", &TabularMdp::num_states)
        .def_readonly("num_actions", &TabularMdp::num_actions)
        .def_readonly("num_features", &TabularMdp::num_features)
        .def_property_readonly("num_rows", &TabularMdp::num_rows, "admissible (state, action) pairs")
        .def_property_readonly("num_nonzeros", &TabularMdp::num_nonzeros, "outcomes over all rows")
        .def_property(
            "discount", [](const TabularMdp &x) { return x.discount; },
            [](TabularMdp &x, double d) {
                if (!(d > 0.0 && d <= 1.0))
                    throw py::value_error("discount must be in (0, 1], got " + std::to_string(d));
                x.discount = d;
            },
            "discount of the infinite-horizon solvers and the ILE; 1 = finite horizon")
        .def_property(
            "horizon", [](const TabularMdp &x) { return x.horizon; },
            [](TabularMdp &x, int h) {
                if (h < 1)
                    throw py::value_error("horizon must be at least 1");
                x.horizon = h;
            },
            "default trajectory length in steps")
        .def_property(
            "start", [](const TabularMdp &x) { return to_numpy(Eigen::VectorXd(x.start)); },
            [](TabularMdp &x, const Eigen::VectorXd &s) { check(learner::set_start(x, s)); },
            "start distribution (S); setting it checks that it is a distribution")
        .def_property_readonly("row_state", [](const TabularMdp &x) { return int_array(x.row_state); })
        .def_property_readonly("row_action", [](const TabularMdp &x) { return int_array(x.row_action); })
        .def_property_readonly("state_row_begin",
                               [](const TabularMdp &x) { return int_array(x.state_row_begin); },
                               "rows of state s are state_row_begin[s]:state_row_begin[s+1]")
        .def_property_readonly("transitions", &transitions,
                               "(indptr, indices, data) of P in CSR form, rows x S (scipy.sparse.csr_matrix order)")
        .def_property_readonly("phi", [](const TabularMdp &x) { return to_numpy(Eigen::MatrixXd(x.phi)); },
                               "features per nonzero of P (nnz x K)")
        .def_property_readonly("expected_phi",
                               [](const TabularMdp &x) { return to_numpy(Eigen::MatrixXd(x.expected_phi)); },
                               "sum_s' P(s'|r) phi(r, s') per row (rows x K)")
        .def_readonly("state_names", &TabularMdp::state_names)
        .def_readonly("action_names", &TabularMdp::action_names)
        .def_readonly("feature_names", &TabularMdp::feature_names)
        .def("row_of", &TabularMdp::row_of, py::arg("state"), py::arg("action"),
             "row of (state, action), or -1 when the action is not admissible")
        .def("validate", [](const TabularMdp &x) { check(x.validate()); },
             "raises ValueError when an invariant does not hold")
        .def("copy", [](const TabularMdp &x) { return std::make_shared<TabularMdp>(x); })
        .def("__repr__", [](const TabularMdp &x) {
            return "<memtirl.TabularMdp S=" + std::to_string(x.num_states) + " A=" +
                   std::to_string(x.num_actions) + " K=" + std::to_string(x.num_features) +
                   " rows=" + std::to_string(x.num_rows()) + " nnz=" + std::to_string(x.num_nonzeros()) +
                   " discount=" + std::to_string(x.discount) + " horizon=" + std::to_string(x.horizon) + ">";
        });

    m.def("load_mdp",
          [](const std::string &path) {
              Expected<TabularMdp> e = [&] {
                  py::gil_scoped_release nogil;
                  return learner::load_mdp(path);
              }();
              return std::make_shared<TabularMdp>(take(std::move(e)));
          },
          py::arg("path"), "Reads a memtirl-mdp JSON file (docs/mdp.md).");
    m.def("onion_mdp",
          [](py::object start, double discount, int horizon) {
              int mode = -1;
              if (py::isinstance<py::str>(start)) {
                  std::string name = start.cast<std::string>();
                  mode = om_start_mode_from_name(name.c_str());
                  if (mode < 0)
                      throw py::value_error("unknown start mode '" + name +
                                            "' (single, conveyor-empty-list, conveyor, uniform)");
              } else {
                  mode = start.cast<int>();
              }
              return std::make_shared<TabularMdp>(take(learner::onion_mdp(mode, discount, horizon)));
          },
          py::arg("start") = "conveyor-empty-list", py::arg("discount") = 0.99, py::arg("horizon") = 50,
          "The onion-sorting MDP (126 states, 7 actions, 8 features) with the start distribution of\n"
          "start mode (name or number: single, conveyor-empty-list, conveyor, uniform; docs/mdp.md).");
}

} // namespace memtirl::python
