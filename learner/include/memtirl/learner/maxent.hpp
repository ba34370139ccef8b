/**
 * @file maxent.hpp
 * @brief Single-task MaxEnt IRL (Ziebart et al. 2008), the reference learner.
 *
 * Maximises the mean log-likelihood per demonstration minus a Gaussian prior:
 *   L(theta) = (1/N) sum_i log P_theta(y_i) - ||theta||^2 / (2 sigma^2 N),
 * with log P_theta the maximum causal entropy likelihood (CausalMaxEnt, the
 * default) or the trajectory-level one, theta . f_i - log Z_theta(s0_i)
 * (TrajectoryMaxEnt), whose gradient is (1/N) sum_i (f_i - E_theta[f | s0_i])
 * - theta / (sigma^2 N). Both gradients are exact (no sampling). Optimised by
 * L-BFGS (lbfgs.hpp) with a stopping rule on the gradient norm.
 */
#ifndef MEMTIRL_LEARNER_MAXENT_HPP
#define MEMTIRL_LEARNER_MAXENT_HPP

#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

struct MaxEntOptions {
    double prior_sigma = 3.0;         ///< Gaussian prior N(0, sigma^2) per weight; <= 0 = none
    int max_iterations = 200;
    double gradient_tolerance = 1e-6; ///< stop when ||grad L||_inf falls below
    LikelihoodModel likelihood = LikelihoodModel::kCausal;
};

struct MaxEntResult {
    Eigen::VectorXd theta;
    int iterations = 0;
    double objective = 0.0; ///< L(theta)
    double gradient_norm = 0.0;
    double seconds = 0.0;
};

/** L(theta) and its gradient (for tests and for callers that optimise themselves). */
Expected<double> maxent_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                  const Eigen::VectorXd &theta, const MaxEntOptions &options,
                                  Eigen::VectorXd *gradient);

Expected<MaxEntResult> maxent_irl(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                  const MaxEntOptions &options = {},
                                  const ProgressCallback &progress = {});

} // namespace memtirl::learner
#endif
