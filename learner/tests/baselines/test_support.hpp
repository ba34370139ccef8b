// Shared fixtures for the baseline tests: the onion MDP, the two published
// behaviours, and demonstrations sampled from their optimal policies.
#ifndef MEMTIRL_LEARNER_TESTS_BASELINES_TEST_SUPPORT_HPP
#define MEMTIRL_LEARNER_TESTS_BASELINES_TEST_SUPPORT_HPP

#include <cstdint>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "memtirl/behaviours.h"
#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"

namespace memtirl::learner::baselines::testing {

inline std::vector<Eigen::VectorXd> default_thetas() {
    om_behaviour_set_t set;
    om_behaviours_default(&set);
    std::vector<Eigen::VectorXd> out;
    for (int b = 0; b < set.count; ++b)
        out.push_back(Eigen::Map<const Eigen::VectorXd>(set.items[b].weights, OM_NUM_FEATURES));
    return out;
}

/** @p per_behaviour demonstrations of @p steps steps from each default
 *  behaviour, interleaved (label b at index 2 i + b), start states drawn from
 *  mdp.start. */
inline std::vector<Trajectory> sample_demos(const TabularMdp &mdp, int per_behaviour, int steps,
                                            uint64_t seed) {
    const std::vector<Eigen::VectorXd> thetas = default_thetas();
    std::vector<std::vector<double>> policies;
    for (const Eigen::VectorXd &th : thetas) {
        Expected<ValueFunction> vf = optimal_policy(mdp, th);
        EXPECT_TRUE(vf.has_value()) << vf.error();
        Expected<std::vector<int8_t>> table = policy_table(mdp, vf->policy);
        EXPECT_TRUE(table.has_value()) << table.error();
        std::vector<double> p(OM_NUM_STATES * OM_NUM_ACTIONS);
        om_policy_from_table(table->data(), p.data());
        policies.push_back(std::move(p));
    }
    om_rng_t rng;
    om_rng_seed(&rng, seed);
    std::vector<Trajectory> demos;
    for (int i = 0; i < per_behaviour; ++i) {
        for (int b = 0; b < static_cast<int>(thetas.size()); ++b) {
            Trajectory y;
            y.id = static_cast<int64_t>(demos.size());
            y.label = b;
            const int s0 = om_rng_categorical(&rng, mdp.start.data(), mdp.num_states);
            // int32_t is the domain's index type; it is int on every supported target.
            static_assert(sizeof(int32_t) == sizeof(int), "index types differ");
            y.states.resize(static_cast<size_t>(steps + 1));
            y.actions.resize(static_cast<size_t>(steps));
            EXPECT_EQ(om_sample_trajectory(policies[static_cast<size_t>(b)].data(), s0, steps, &rng,
                                           reinterpret_cast<int32_t *>(y.states.data()),
                                           reinterpret_cast<int32_t *>(y.actions.data())),
                      0);
            demos.push_back(std::move(y));
        }
    }
    return demos;
}

inline std::vector<int> labels_of(const std::vector<Trajectory> &demos) {
    std::vector<int> out;
    for (const Trajectory &y : demos) out.push_back(y.label);
    return out;
}

/**
 * A three-state, two-action, two-feature MDP small enough to integrate a
 * posterior on a grid: action 0 stays, action 1 advances to s+1 mod 3 with
 * probability 0.8 (else stays); feature 0 = arriving in or staying at state 2,
 * feature 1 = choosing to stay.
 */
inline TabularMdp tiny_mdp(double discount = 0.9) {
    TabularMdp m;
    m.num_states = 3;
    m.num_actions = 2;
    m.num_features = 2;
    m.discount = discount;
    m.horizon = 10;
    std::vector<Eigen::Triplet<double>> trip;
    std::vector<Eigen::RowVector2d> phi;
    int row = 0;
    for (int s = 0; s < 3; ++s) {
        m.state_row_begin.push_back(row);
        for (int a = 0; a < 2; ++a, ++row) {
            m.row_state.push_back(s);
            m.row_action.push_back(a);
            std::vector<std::pair<int, double>> out;
            if (a == 0) {
                out = {{s, 1.0}};
            } else {
                const int n = (s + 1) % 3;
                out = {{s, 0.2}, {n, 0.8}};
                if (n < s) std::swap(out[0], out[1]);
            }
            for (auto [sn, p] : out) {
                trip.emplace_back(row, sn, p);
                phi.push_back(Eigen::RowVector2d(sn == 2 ? 1.0 : 0.0, a == 0 ? 1.0 : 0.0));
            }
        }
    }
    m.state_row_begin.push_back(row);
    m.P.resize(row, 3);
    m.P.setFromTriplets(trip.begin(), trip.end());
    m.P.makeCompressed();
    m.phi.resize(static_cast<int>(phi.size()), 2);
    for (size_t j = 0; j < phi.size(); ++j) m.phi.row(static_cast<int>(j)) = phi[j];
    m.expected_phi = Eigen::MatrixXd::Zero(row, 2);
    int j = 0;
    for (int r = 0; r < row; ++r)
        for (SparseRowMatrix::InnerIterator it(m.P, r); it; ++it, ++j)
            m.expected_phi.row(r) += it.value() * m.phi.row(j);
    m.start = Eigen::VectorXd::Constant(3, 1.0 / 3.0);
    return m;
}

} // namespace memtirl::learner::baselines::testing
#endif
