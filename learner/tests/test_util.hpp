// Shared fixtures of the learner tests: a tiny stochastic MDP with arbitrary
// features, and demonstrations of the onion experts.
#ifndef MEMTIRL_LEARNER_TEST_UTIL_HPP
#define MEMTIRL_LEARNER_TEST_UTIL_HPP

#include <string>
#include <vector>

#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/sampling.hpp"
#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

extern "C" {
#include "memtirl/mdp_file.h"
}

namespace memtirl::learner::testing {

/** 3 states, 2 actions, 2 features; state 1 has one action; every row has
 *  2 or 3 outcomes including a self-loop; start (0.5, 0.2, 0.3). */
inline TabularMdp tiny_mdp(double discount = 0.9)
{
    struct Out {
        int s, a, next;
        double p, f0, f1;
    };
    const std::vector<Out> outs = {
        {0, 0, 0, 0.3, 0.0, 1.0}, {0, 0, 1, 0.7, 1.0, 0.0},
        {0, 1, 0, 0.2, 0.5, 0.5}, {0, 1, 2, 0.8, 0.0, -1.0},
        {1, 0, 0, 0.5, -0.5, 0.0}, {1, 0, 1, 0.25, 0.0, 0.0}, {1, 0, 2, 0.25, 1.0, 1.0},
        {2, 0, 2, 0.6, 0.0, 0.3}, {2, 0, 0, 0.4, 1.0, 0.0},
        {2, 1, 1, 0.9, 0.2, 0.8}, {2, 1, 2, 0.1, 0.0, 0.0},
    };
    std::vector<mdp_file_row_t> rows;
    std::vector<int32_t> next;
    std::vector<double> prob, phi;
    for (size_t o = 0; o < outs.size(); ++o) {
        if (rows.empty() || rows.back().state != outs[o].s || rows.back().action != outs[o].a)
            rows.push_back({outs[o].s, outs[o].a, (int32_t)o, 0});
        rows.back().num_outcomes++;
        next.push_back(outs[o].next);
        prob.push_back(outs[o].p);
        phi.push_back(outs[o].f0);
        phi.push_back(outs[o].f1);
    }
    double start[3] = {0.5, 0.2, 0.3};
    mdp_file_t f{};
    f.num_states = 3;
    f.num_actions = 2;
    f.num_features = 2;
    f.discount = discount;
    f.horizon = 3;
    f.start = start;
    f.num_rows = (int32_t)rows.size();
    f.rows = rows.data();
    f.num_outcomes = (int32_t)next.size();
    f.outcome_next = next.data();
    f.outcome_prob = prob.data();
    f.outcome_phi = phi.data();
    Expected<TabularMdp> m = mdp_from_file(f);
    return m ? *m : TabularMdp{};
}

/** Optimal policies of the behaviours of @p path ("" = defaults). */
inline std::vector<Policy> expert_policies(const TabularMdp &mdp, const std::string &path,
                                           std::vector<Eigen::VectorXd> *thetas = nullptr)
{
    std::vector<Policy> out;
    Expected<std::vector<Behaviour>> bs = load_behaviours(path);
    if (!bs)
        return out;
    for (const Behaviour &b : *bs) {
        out.push_back(optimal_policy(mdp, b.theta)->policy);
        if (thetas)
            thetas->push_back(b.theta);
    }
    return out;
}

inline std::vector<int> labels_of(const std::vector<Trajectory> &demos)
{
    std::vector<int> l;
    for (const Trajectory &t : demos)
        l.push_back(t.label);
    return l;
}

} // namespace memtirl::learner::testing
#endif
