// Demonstrations, expert sampling and every learning method of the registry.
// learn() runs the method with the GIL released; its progress callback takes
// the GIL back for a moment to run Python's signal handlers (so Ctrl-C raises
// KeyboardInterrupt within one iteration) and the user's callback.
#include <cmath>
#include <optional>

#include "common.hpp"
#include "memtirl/learner/experts.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::python {

namespace {

using namespace learner;

struct CancelledTag {};

struct PyLearnResult {
    std::string method;
    py::array weights, mixture, assignment, policies;
    std::vector<py::array> demos;
    int iterations = 0;
    double objective = 0.0, gradient_norm = 0.0, seconds = 0.0;
};

PyLearnResult to_python(MultiTaskResult &&r, const TabularMdp &mdp)
{
    const auto D = static_cast<py::ssize_t>(r.behaviours.size());
    Eigen::MatrixXd w(D, mdp.num_features);
    Eigen::VectorXd mix(D);
    py::array_t<int8_t> pol({D, static_cast<py::ssize_t>(mdp.num_states)});
    auto pw = pol.mutable_unchecked<2>();
    std::vector<py::array> demos;
    for (py::ssize_t d = 0; d < D; ++d) {
        const LearnedBehaviour &b = r.behaviours[d];
        w.row(d) = b.theta.transpose();
        mix[d] = b.mixture_weight;
        for (int s = 0; s < mdp.num_states; ++s)
            pw(d, s) = s < static_cast<int>(b.policy.size()) ? b.policy[s] : -1;
        py::array_t<int32_t> idx(static_cast<py::ssize_t>(b.demos.size()));
        std::copy(b.demos.begin(), b.demos.end(), idx.mutable_data());
        demos.push_back(std::move(idx));
    }
    py::array_t<int32_t> asg(static_cast<py::ssize_t>(r.assignment.size()));
    std::copy(r.assignment.begin(), r.assignment.end(), asg.mutable_data());
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> wr = w;
    return {r.method,   to_numpy(std::move(wr)), to_numpy(std::move(mix)), std::move(asg), std::move(pol),
            std::move(demos), r.iterations, r.objective,      r.gradient_norm,    r.seconds};
}

std::map<std::string, double> params_from(const py::dict &kw)
{
    std::map<std::string, double> out;
    for (auto item : kw) {
        std::string key = py::str(item.first);
        py::handle v = item.second;
        if (py::isinstance<py::bool_>(v))
            out[key] = v.cast<bool>() ? 1.0 : 0.0;
        else if (PyNumber_Check(v.ptr()) && !py::isinstance<py::str>(v))
            out[key] = py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>();
        else
            throw py::type_error("parameter '" + key + "' must be a number or a bool");
    }
    return out;
}

PyLearnResult run_learn(const std::string &name, const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                        uint64_t seed, int max_clusters, int max_iterations, py::object progress,
                        const py::kwargs &kw)
{
    std::unique_ptr<Method> method = make_method(name);
    if (!method) {
        std::string known;
        for (const std::string &n : method_names())
            known += (known.empty() ? "" : ", ") + n;
        throw py::value_error("unknown method '" + name + "' (known: " + known + ")");
    }
    MethodOptions opt;
    opt.seed = seed;
    opt.max_clusters = max_clusters;
    opt.max_iterations = max_iterations;
    opt.params = params_from(kw);
    bool stop = false, user_stop = false;
    ProgressCallback cb = [&](const Progress &p) -> bool {
        if (stop)
            return false;
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
            stop = true; // the handler's exception (KeyboardInterrupt) is now set
            return false;
        }
        if (progress.is_none())
            return true;
        try {
            py::object r = progress(p);
            if (!r.is_none() && !r.cast<bool>()) {
                stop = user_stop = true;
                return false;
            }
        } catch (py::error_already_set &e) {
            e.restore();
            stop = true;
            return false;
        }
        return true;
    };
    Expected<MultiTaskResult> r = [&] {
        py::gil_scoped_release nogil;
        return method->learn(mdp, demos, opt, cb);
    }();
    if (stop && PyErr_Occurred())
        throw py::error_already_set();
    if (user_stop || (!r && r.status().code() == ErrorCode::kCancelled && !PyErr_Occurred()))
    {
        py::object cls = py::module_::import("memtirl._core").attr("Cancelled");
        PyErr_SetString(cls.ptr(), "the progress callback cancelled the run");
        throw py::error_already_set();
    }
    return to_python(take(std::move(r)), mdp);
}

std::vector<ExpertPolicy> experts_for(const TabularMdp &mdp, const std::vector<Eigen::VectorXd> &thetas,
                                      const std::string &models)
{
    std::vector<std::string> names;
    for (size_t b = 0; b < thetas.size(); ++b)
        names.push_back(std::to_string(b));
    std::vector<ExpertModel> spec = take(parse_expert_models(models, names));
    std::vector<ExpertPolicy> out;
    for (size_t b = 0; b < thetas.size(); ++b) {
        Expected<ExpertPolicy> e = [&] {
            py::gil_scoped_release nogil;
            return make_expert_policy(mdp, thetas[b], spec[b]);
        }();
        out.push_back(take(std::move(e)));
    }
    return out;
}

void bind_trajectory(py::module_ &m)
{
    py::class_<Trajectory>(m, "Trajectory", R"(A demonstration s_0 a_0 s_1 ... a_{T-1} s_T
(len(states) = len(actions) + 1), or ending on an action whose outcome was not
recorded (len(states) = len(actions)). label is for evaluation only; learners
never read it.)")
        .def(py::init([](std::vector<int> states, std::vector<int> actions, int label, int64_t id) {
                 Trajectory t;
                 t.states = std::move(states);
                 t.actions = std::move(actions);
                 t.label = label;
                 t.id = id;
                 return t;
             }),
             py::arg("states"), py::arg("actions"), py::arg("label") = -1, py::arg("id") = 0)
        .def_readwrite("states", &Trajectory::states)
        .def_readwrite("actions", &Trajectory::actions)
        .def_readwrite("label", &Trajectory::label)
        .def_readwrite("id", &Trajectory::id)
        .def_property_readonly("steps", &Trajectory::steps)
        .def("__repr__", [](const Trajectory &t) {
            return "<memtirl.Trajectory id=" + std::to_string(t.id) + " steps=" + std::to_string(t.steps()) +
                   " label=" + std::to_string(t.label) + ">";
        });
    m.def("validate_trajectories", [](const TabularMdp &mdp, const std::vector<Trajectory> &t) {
        check(learner::validate_trajectories(mdp, t));
    }, py::arg("mdp"), py::arg("demos"), "Raises ValueError naming the first bad demonstration and step.");
    m.def("feature_counts", [](const TabularMdp &mdp, const Trajectory &t) {
        check(validate_trajectory(mdp, t));
        return to_numpy(take(learner::feature_counts(mdp, t)));
    }, py::arg("mdp"), py::arg("demo"), "f(y) = sum_t phi(s_t, a_t, s_{t+1}).");
    m.def("empirical_feature_counts", [](const TabularMdp &mdp, const std::vector<Trajectory> &t) {
        check(learner::validate_trajectories(mdp, t));
        return to_numpy(take(learner::empirical_feature_counts(mdp, t)));
    }, py::arg("mdp"), py::arg("demos"), "Mean feature counts of a set of demonstrations.");
    m.def("load_trajectories", [](const std::string &path, std::shared_ptr<TabularMdp> mdp) {
        if (mdp)
            return take(learner::load_trajectories(path, *mdp));
        return take(learner::load_trajectories(path));
    }, py::arg("path"), py::arg("mdp") = nullptr,
       "Reads a memtirl trajectory file; with `mdp`, validates every step (errors name file and line).");
    m.def("save_trajectories", [](const std::string &path, const std::vector<Trajectory> &t) {
        check(learner::save_trajectories(path, t));
    }, py::arg("path"), py::arg("demos"));
}

} // namespace

void bind_learn(py::module_ &m)
{
    py::register_exception<SolverError>(m, "SolverError", PyExc_RuntimeError);
    static py::exception<CancelledTag> cancelled(m, "Cancelled", PyExc_Exception);
    bind_trajectory(m);

    py::class_<Progress>(m, "Progress", "What a learning method reports once per iteration.")
        .def_readonly("iteration", &Progress::iteration)
        .def_readonly("objective", &Progress::objective)
        .def_readonly("gradient_norm", &Progress::gradient_norm)
        .def_readonly("clusters", &Progress::clusters)
        .def_readonly("progress", &Progress::progress, "0..1, an estimate");

    py::class_<PyLearnResult>(m, "LearnResult", "The behaviours a method found.")
        .def_readonly("method", &PyLearnResult::method)
        .def_readonly("weights", &PyLearnResult::weights, "D x K reward weights, one row per behaviour")
        .def_readonly("mixture", &PyLearnResult::mixture, "D mixture weights (sum 1)")
        .def_readonly("assignment", &PyLearnResult::assignment, "N: behaviour index of every demonstration")
        .def_readonly("policies", &PyLearnResult::policies,
                      "D x S int8: each behaviour's optimal action per state (-1 none)")
        .def_readonly("demos", &PyLearnResult::demos, "per behaviour: indices of its demonstrations")
        .def_readonly("iterations", &PyLearnResult::iterations)
        .def_readonly("objective", &PyLearnResult::objective, "the method's own objective at the result")
        .def_readonly("gradient_norm", &PyLearnResult::gradient_norm)
        .def_readonly("seconds", &PyLearnResult::seconds)
        .def_property_readonly("num_behaviours", [](const PyLearnResult &r) { return r.demos.size(); });

    m.def("method_names", &method_names, "Names of every learning method, in registry order.");
    m.def("method_description", [](const std::string &name) {
        std::unique_ptr<Method> meth = make_method(name);
        if (!meth)
            throw py::value_error("unknown method '" + name + "'");
        return meth->description();
    }, py::arg("name"), "One line: what the method does and its parameter keys.");
    m.def("learn", &run_learn, py::arg("method"), py::arg("mdp"), py::arg("demos"), py::kw_only(),
          py::arg("seed") = 1, py::arg("max_clusters") = 6, py::arg("max_iterations") = 0,
          py::arg("progress") = py::none(),
          R"(Runs a learning method ("maxent", "memtirl", "emmlirl", "dpmbirl") on unlabeled
demonstrations. Method parameters are keyword arguments (numbers or bools; see
method_description(name)); an unknown one is a ValueError. The GIL is released
while it runs; Ctrl-C raises KeyboardInterrupt within one iteration. `progress`
is called with a Progress each iteration; returning False raises Cancelled.)");

    m.def("expert_policy", [](const TabularMdp &mdp, Eigen::VectorXd theta, const std::string &model) {
        ExpertPolicy e = experts_for(mdp, {theta}, model).front();
        const py::ssize_t C = e.columns();
        py::array_t<int32_t> opt({C, static_cast<py::ssize_t>(mdp.num_states)});
        auto w = opt.mutable_unchecked<2>();
        for (py::ssize_t c = 0; c < C; ++c)
            for (int s = 0; s < mdp.num_states; ++s)
                w(c, s) = e.optimal[c][s];
        return py::make_tuple(to_numpy(std::move(e.prob)), std::move(opt), e.deterministic);
    }, py::arg("mdp"), py::arg("theta"), py::arg("model") = "hard",
       "An expert's policy for reward `theta`: (probability per row x C, optimal action C x S,\n"
       "deterministic). model: \"hard\", \"eps:E\" or \"boltzmann:B\"; C = 1 when mdp.discount < 1,\n"
       "else mdp.horizon (column t acts at time t).");
    m.def("sample_demonstrations",
          [](const TabularMdp &mdp, std::vector<Eigen::VectorXd> thetas, int n, std::optional<int> steps,
             uint64_t seed, const std::string &models) {
              std::vector<ExpertPolicy> ex = experts_for(mdp, thetas, models);
              int T = steps ? *steps : mdp.horizon;
              Expected<std::vector<Trajectory>> r = [&] {
                  py::gil_scoped_release nogil;
                  return sample_expert_demonstrations(mdp, ex, n, T, seed);
              }();
              return take(std::move(r));
          },
          py::arg("mdp"), py::arg("thetas"), py::arg("n"), py::arg("steps") = py::none(), py::arg("seed") = 1,
          py::arg("models") = "hard",
          "n demonstrations from experts with true rewards `thetas` (behaviour b gives n/B of them,\n"
          "label = b), shuffled; `models` as memtirl-experiment --expert (\"hard\", \"eps:0.1\",\n"
          "\"0=hard,1=boltzmann:20\").");
}

} // namespace memtirl::python
