// The benchmark generators of tools/problem (docs/problems.md). Each takes a
// parameter object (unknown attributes are an AttributeError) and returns the
// MDP and the experts' true rewards.
#include "common.hpp"
#include "memtirl/problem/problem.hpp"

namespace memtirl::python {

namespace {

using namespace problem;

struct PyProblem {
    std::string kind, command;
    std::shared_ptr<TabularMdp> mdp;
    std::vector<std::string> behaviour_names, behaviour_descriptions;
    py::array weights;
};

PyProblem to_python(const Problem &p)
{
    std::string err = check_problem(p);
    if (!err.empty())
        throw SolverError("generator produced an inconsistent problem: " + err);
    SuccessorArrays a;
    a.num_states = p.num_states;
    a.num_actions = p.num_actions;
    a.discount = p.discount;
    a.horizon = p.horizon;
    a.row_state = Eigen::Map<const Eigen::VectorXi>(p.row_state.data(), p.num_rows());
    a.row_action = Eigen::Map<const Eigen::VectorXi>(p.row_action.data(), p.num_rows());
    a.row_begin = Eigen::Map<const Eigen::VectorXi>(p.row_begin.data(), p.num_rows() + 1);
    a.next = Eigen::Map<const Eigen::VectorXi>(p.next.data(), static_cast<long>(p.next.size()));
    a.prob = Eigen::Map<const Eigen::VectorXd>(p.prob.data(), static_cast<long>(p.prob.size()));
    a.start = Eigen::Map<const Eigen::VectorXd>(p.start.data(), p.num_states);
    a.support = p.support == FeatureSupport::kState ? "state" : "state_action";
    long rows = p.support == FeatureSupport::kState ? p.num_states : p.num_rows();
    a.phi = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        p.phi.data(), rows, p.num_features);
    a.state_names = p.state_names;
    a.action_names = p.action_names;
    a.feature_names = p.feature_names;
    PyProblem out;
    out.kind = p.kind;
    out.command = p.command;
    out.mdp = std::make_shared<TabularMdp>(mdp_from_successors(a));
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w(p.behaviours.size(), p.num_features);
    for (size_t b = 0; b < p.behaviours.size(); ++b) {
        out.behaviour_names.push_back(p.behaviours[b].name);
        out.behaviour_descriptions.push_back(p.behaviours[b].description);
        for (int k = 0; k < p.num_features; ++k)
            w(static_cast<long>(b), k) = p.behaviours[b].weights[k];
    }
    out.weights = to_numpy(std::move(w));
    return out;
}

template <class Params>
PyProblem generate(bool (*make)(const Params &, Problem &, std::string &), const Params &params)
{
    Problem p;
    std::string err;
    bool ok;
    {
        py::gil_scoped_release nogil;
        ok = make(params, p, err);
    }
    if (!ok)
        throw py::value_error(err);
    return to_python(p);
}

} // namespace

void bind_problem(py::module_ &m)
{
    py::class_<PyProblem>(m, "Problem", "A generated benchmark: the MDP and each expert's true reward weights.")
        .def_readonly("kind", &PyProblem::kind)
        .def_readonly("command", &PyProblem::command, "the parameters that made it")
        .def_readonly("mdp", &PyProblem::mdp)
        .def_readonly("behaviour_names", &PyProblem::behaviour_names)
        .def_readonly("behaviour_descriptions", &PyProblem::behaviour_descriptions)
        .def_readonly("weights", &PyProblem::weights, "E x K: one row of true reward weights per expert");

    py::enum_<FeatureSupport>(m, "FeatureSupport")
        .value("STATE", FeatureSupport::kState)
        .value("STATE_ACTION", FeatureSupport::kStateAction);

    py::class_<GridworldParams>(m, "GridworldParams", "Choi & Kim 2012's multi-reward GridWorld.")
        .def(py::init<>())
        .def_readwrite("size", &GridworldParams::size)
        .def_readwrite("block", &GridworldParams::block)
        .def_readwrite("slip", &GridworldParams::slip)
        .def_readwrite("discount", &GridworldParams::discount)
        .def_readwrite("horizon", &GridworldParams::horizon)
        .def_readwrite("experts", &GridworldParams::experts)
        .def_readwrite("nonzero", &GridworldParams::nonzero)
        .def_readwrite("seed", &GridworldParams::seed);
    py::class_<HighwayParams>(m, "HighwayParams", "Choi & Kim 2012's highway (highway3.m).")
        .def(py::init<>())
        .def_readwrite("lanes", &HighwayParams::lanes)
        .def_readwrite("cells", &HighwayParams::cells)
        .def_readwrite("car_size", &HighwayParams::car_size)
        .def_readwrite("appear", &HighwayParams::appear)
        .def_readwrite("lane_success", &HighwayParams::lane_success)
        .def_readwrite("speed_success", &HighwayParams::speed_success)
        .def_readwrite("discount", &HighwayParams::discount)
        .def_readwrite("horizon", &HighwayParams::horizon)
        .def_readwrite("drivers", &HighwayParams::drivers);
    py::class_<ObjectworldParams>(m, "ObjectworldParams", "Levine, Popovic & Koltun 2011's ObjectWorld.")
        .def(py::init<>())
        .def_readwrite("size", &ObjectworldParams::size)
        .def_readwrite("inner_colours", &ObjectworldParams::inner_colours)
        .def_readwrite("outer_colours", &ObjectworldParams::outer_colours)
        .def_readwrite("placement", &ObjectworldParams::placement)
        .def_readwrite("determinism", &ObjectworldParams::determinism)
        .def_readwrite("continuous", &ObjectworldParams::continuous)
        .def_readwrite("discount", &ObjectworldParams::discount)
        .def_readwrite("horizon", &ObjectworldParams::horizon)
        .def_readwrite("experts", &ObjectworldParams::experts)
        .def_readwrite("reward_model", &ObjectworldParams::reward_model)
        .def_readwrite("nonzero", &ObjectworldParams::nonzero)
        .def_readwrite("seed", &ObjectworldParams::seed);
    py::class_<GarnetParams>(m, "GarnetParams", "Random Garnet MDPs (Archibald, McKinnon & Thomas 1995).")
        .def(py::init<>())
        .def_readwrite("states", &GarnetParams::states)
        .def_readwrite("actions", &GarnetParams::actions)
        .def_readwrite("branching", &GarnetParams::branching)
        .def_readwrite("features", &GarnetParams::features)
        .def_readwrite("feature_type", &GarnetParams::feature_type)
        .def_readwrite("support", &GarnetParams::support)
        .def_readwrite("start", &GarnetParams::start)
        .def_readwrite("discount", &GarnetParams::discount)
        .def_readwrite("horizon", &GarnetParams::horizon)
        .def_readwrite("experts", &GarnetParams::experts)
        .def_readwrite("nonzero", &GarnetParams::nonzero)
        .def_readwrite("seed", &GarnetParams::seed);

    m.def("make_gridworld", [](const GridworldParams &p) { return generate(&make_gridworld, p); }, py::arg("params"));
    m.def("make_highway", [](const HighwayParams &p) { return generate(&make_highway, p); }, py::arg("params"));
    m.def("make_objectworld", [](const ObjectworldParams &p) { return generate(&make_objectworld, p); },
          py::arg("params"));
    m.def("make_garnet", [](const GarnetParams &p) { return generate(&make_garnet, p); }, py::arg("params"));
}

} // namespace memtirl::python
