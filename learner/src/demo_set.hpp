// Demonstrations reduced to what the trajectory-level likelihood needs
// (private header): feature counts, start state and length of each.
#ifndef MEMTIRL_LEARNER_DEMO_SET_HPP
#define MEMTIRL_LEARNER_DEMO_SET_HPP

#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

struct DemoSet {
    int n = 0;
    Eigen::MatrixXd F;          ///< K x N feature counts
    std::vector<int> s0;        ///< start state per demo
    std::vector<int> steps;     ///< length per demo
    std::vector<int> lengths;   ///< distinct lengths
    std::vector<int> length_of; ///< index into lengths per demo
    int max_steps = 0;
};

Expected<DemoSet> make_demo_set(const TabularMdp &mdp, const std::vector<Trajectory> &demos);

/** sum_i weight_i E_theta[f | s0_i] with one forward pass per distinct length.
 *  engine.backward() must have run for the same theta and >= max_steps. */
Eigen::VectorXd weighted_expected_features(TrajectoryMaxEnt &engine, const DemoSet &ds,
                                           const Eigen::VectorXd &weight);

/** log P_theta(y_i) without the dynamics term, for every demo. */
Eigen::VectorXd demo_log_likelihoods(const TrajectoryMaxEnt &engine, const DemoSet &ds);

} // namespace memtirl::learner
#endif
