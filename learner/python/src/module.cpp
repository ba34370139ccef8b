// memtirl._core: the learner's public C++ API (learner/include) for Python.
// The pure-Python package memtirl re-exports it and adds the dense and
// seals/imitation conversions, the bus signing and the LCM types.
#include "common.hpp"

PYBIND11_MODULE(_core, m)
{
    m.doc() = "memtirl's tabular MDP solvers, IRL methods, metrics and problem generators (C++).";
    memtirl::python::bind_mdp(m);
    memtirl::python::bind_solvers(m);
    memtirl::python::bind_learn(m);
    memtirl::python::bind_metrics(m);
    memtirl::python::bind_problem(m);
    memtirl::python::bind_wire(m);
}
