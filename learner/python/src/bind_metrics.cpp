// Evaluation metrics of metrics.hpp: ILE (three forms), its mean and matched
// forms, the expected value difference, and the clustering scores.
#include "common.hpp"
#include "memtirl/learner/metrics.hpp"

namespace memtirl::python {

namespace {

using namespace learner;

template <class F>
auto nogil(F &&f)
{
    py::gil_scoped_release release;
    return f();
}

} // namespace

void bind_metrics(py::module_ &m)
{
    py::class_<Ile>(m, "Ile", R"(Inverse learning error (paper, Metrics; docs/memtirl.md):
ile / ile_pct over the states the true optimal policy reaches from the start
support, ile_all / ile_all_pct over all states, ile_start the start-weighted
scalar form (averaged over demonstrations: the expected value difference).)")
        .def_readonly("ile", &Ile::ile)
        .def_readonly("ile_pct", &Ile::ile_pct)
        .def_readonly("ile_all", &Ile::ile_all)
        .def_readonly("ile_all_pct", &Ile::ile_all_pct)
        .def_readonly("ile_start", &Ile::ile_start)
        .def_readonly("num_states", &Ile::num_states)
        .def("__repr__", [](const Ile &i) {
            return "<memtirl.Ile ile=" + std::to_string(i.ile) + " ile_pct=" + std::to_string(i.ile_pct) +
                   " ile_start=" + std::to_string(i.ile_start) + ">";
        });
    py::class_<MatchedIle>(m, "MatchedIle", "ILE per true behaviour against its majority cluster.")
        .def_readonly("mean", &MatchedIle::mean)
        .def_readonly("match", &MatchedIle::match, "per true behaviour: its majority cluster, -1 if absent");

    m.def("inverse_learning_error",
          [](const TabularMdp &mdp, Eigen::VectorXd t, Eigen::VectorXd l) {
              return take(nogil([&] { return learner::inverse_learning_error(mdp, t, l); }));
          },
          py::arg("mdp"), py::arg("theta_true"), py::arg("theta_learned"),
          "ILE of one (true, learned) reward pair: values of both optimal policies under the true reward.");
    m.def("mean_inverse_learning_error",
          [](const TabularMdp &mdp, std::vector<Eigen::VectorXd> truth, std::vector<int> labels,
             std::vector<Eigen::VectorXd> learned, std::vector<int> assignment) {
              return take(nogil([&] {
                  return learner::mean_inverse_learning_error(mdp, truth, labels, learned, assignment);
              }));
          },
          py::arg("mdp"), py::arg("true_thetas"), py::arg("labels"), py::arg("learned_thetas"),
          py::arg("assignment"),
          "Mean ILE over demonstrations: demonstration i has true reward true_thetas[labels[i]] and\n"
          "learned reward learned_thetas[assignment[i]].");
    m.def("matched_inverse_learning_error",
          [](const TabularMdp &mdp, std::vector<Eigen::VectorXd> truth, std::vector<int> labels,
             std::vector<Eigen::VectorXd> learned, std::vector<int> assignment) {
              return take(nogil([&] {
                  return learner::matched_inverse_learning_error(mdp, truth, labels, learned, assignment);
              }));
          },
          py::arg("mdp"), py::arg("true_thetas"), py::arg("labels"), py::arg("learned_thetas"),
          py::arg("assignment"),
          "Matched ILE: each true behaviour scored once against the cluster holding most of its\n"
          "demonstrations, averaged over behaviours.");
    m.def("expected_value_difference",
          [](const TabularMdp &mdp, std::vector<Eigen::VectorXd> truth, std::vector<int> labels,
             std::vector<Eigen::VectorXd> learned, std::vector<int> assignment) {
              return take(nogil([&] {
                         return learner::mean_inverse_learning_error(mdp, truth, labels, learned, assignment);
                     })).ile_start;
          },
          py::arg("mdp"), py::arg("true_thetas"), py::arg("labels"), py::arg("learned_thetas"),
          py::arg("assignment"),
          "EVD (Choi & Kim 2012): the mean over demonstrations of sum_s start(s) (V*(s) - V^L(s))\n"
          "under the true reward, i.e. mean_inverse_learning_error(...).ile_start.");
    m.def("adjusted_rand_index",
          [](std::vector<int> a, std::vector<int> b) { return take(learner::adjusted_rand_index(a, b)); },
          py::arg("truth"), py::arg("predicted"), "Adjusted Rand index (Hubert & Arabie).");
    m.def("normalized_mutual_information",
          [](std::vector<int> a, std::vector<int> b) {
              return take(learner::normalized_mutual_information(a, b));
          },
          py::arg("truth"), py::arg("predicted"), "NMI with the arithmetic-mean normalisation (natural logs).");
    m.def("pairwise_f_score",
          [](std::vector<int> a, std::vector<int> b) { return take(learner::pairwise_f_score(a, b)); },
          py::arg("truth"), py::arg("predicted"), "Pairwise clustering F-score (Choi & Kim 2012).");
    m.def("count_clusters", &learner::count_clusters, py::arg("assignment"), "Number of distinct values.");
    m.def("reachable_states",
          [](const TabularMdp &mdp, std::vector<int> policy) {
              if (static_cast<int>(policy.size()) != mdp.num_states)
                  throw py::value_error("policy must have num_states entries");
              return learner::reachable_states(mdp, policy);
          },
          py::arg("mdp"), py::arg("policy"),
          "States a deterministic policy reaches with positive probability from the start support.");
}

} // namespace memtirl::python
