// Shared helpers of the memtirl Python extension: turning the learner's
// Status/Expected into Python exceptions (raised with the GIL held, after the
// C++ call returned) and moving Eigen results into numpy without a copy.
#ifndef MEMTIRL_PYTHON_COMMON_HPP
#define MEMTIRL_PYTHON_COMMON_HPP

#include <memory>
#include <string>
#include <utility>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

namespace memtirl::python {

namespace py = pybind11;
using learner::ErrorCode;
using learner::Expected;
using learner::Status;
using learner::TabularMdp;

/** Raised for ErrorCode::kNumerical and kInternal (ValueError for bad input,
 *  OSError for files, KeyboardInterrupt for a cancelled run). */
struct SolverError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/** Throws the Python exception that matches the status' code. */
[[noreturn]] void raise_status(const Status &st);

inline void check(const Status &st)
{
    if (!st)
        raise_status(st);
}

template <class T>
T take(Expected<T> &&e)
{
    if (!e)
        raise_status(e.status());
    return std::move(*e);
}

/** A numpy array that owns the Eigen object (moved, not copied). */
template <class M>
py::array to_numpy(M &&m)
{
    return py::cast(std::forward<M>(m), py::return_value_policy::move);
}

/** One TabularMdp shared between Python objects (results keep it alive). */
using MdpPtr = std::shared_ptr<const TabularMdp>;

void bind_mdp(py::module_ &m);
void bind_solvers(py::module_ &m);
void bind_learn(py::module_ &m);
void bind_metrics(py::module_ &m);
void bind_problem(py::module_ &m);
void bind_wire(py::module_ &m);

/** Builds an MDP from successor lists (the layout of docs/mdp.md):
 *  rows (row_state, row_action) sorted by state then action, outcomes of row r
 *  in [row_begin[r], row_begin[r+1]) with next states and probabilities, and
 *  features per outcome ("transition"), per row ("state_action") or per state
 *  ("state", the features of the row's source state). */
struct SuccessorArrays {
    int num_states = 0, num_actions = 0;
    double discount = 0.99;
    int horizon = 50;
    Eigen::VectorXi row_state, row_action, row_begin, next;
    Eigen::VectorXd prob, start;
    Eigen::MatrixXd phi;
    std::string support;
    std::vector<std::string> state_names, action_names, feature_names;
};
TabularMdp mdp_from_successors(const SuccessorArrays &a);

} // namespace memtirl::python
#endif
