/**
 * @file dpm_birl.hpp
 * @brief DPM-BIRL: Dirichlet-process mixture of Bayesian IRL rewards, sampled
 *        by MCMC (Choi and Kim, "Nonparametric Bayesian inverse reinforcement
 *        learning for multiple reward functions", NIPS 2012).
 *
 * Model: assignments c follow a Chinese restaurant process with concentration
 * alpha (truncated at max_clusters tables); each cluster's weights theta_k
 * have the prior N(0, sigma^2 I) truncated to the box [-bound, bound]^K (the
 * published "N(0, 0.1^2) clipped to [-1, 1]": clipping is implemented as
 * truncation, so every move stays an exact Metropolis-Hastings step); and
 *   log P(y_i | theta) = sum_t [beta Q*(s_t,a_t) - log sum_a exp(beta Q*(s_t,a))]
 * with Q* the optimal (hard) discounted Q of theta . phi (boltzmann.hpp).
 *
 * One sweep:
 *  - for every demonstration, an MH move of its cluster with the
 *    Chinese-restaurant proposal (Neal 2000, algorithm 5): c* drawn with
 *    probability proportional to the size of each other cluster, or alpha for
 *    a new one whose weights are drawn from the prior; accepted with
 *    probability min(1, P(y_i | theta_c*) / P(y_i | theta_c_i));
 *  - for every cluster, weight_steps Langevin (MALA) moves:
 *    theta' = theta + (tau^2/2) grad log p(theta | Y_k) + tau eps, with the
 *    exact gradient (the derivative of Q* from the greedy policy's discounted feature
 *    expectations, one sparse solve) and the MH correction for the asymmetric
 *    proposal; proposals outside the box are rejected. The step is
 *    tau_k = step_size * m / sqrt(n_k) for a cluster of n_k demonstrations,
 *    m a multiplier tuned during burn-in (Robbins-Monro towards acceptance
 *    0.574) and frozen afterwards, so the chain after burn-in is a fixed
 *    MH kernel.
 * The maximum a posteriori sample over all sweeps (joint log posterior of
 * c and theta, including the CRP prior and the truncated prior's
 * normaliser) is the result.
 */
#ifndef MEMTIRL_LEARNER_BASELINES_DPM_BIRL_HPP
#define MEMTIRL_LEARNER_BASELINES_DPM_BIRL_HPP

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/method.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner::baselines {

struct DpmBirlOptions {
    int iterations = 500;     ///< sweeps in all, burn-in included
    int burn_in = 150;        ///< sweeps that tune the step and are left out of the trace
    double alpha = 1.0;       ///< DP concentration
    double beta = 10.0;       ///< Boltzmann inverse temperature
    double prior_sigma = 0.1; ///< prior standard deviation of every weight
    double weight_bound = 1.0;///< prior support [-bound, bound] per weight
    double step_size = 0.15;  ///< Langevin step tau for a one-demonstration cluster (before tuning)
    bool adapt_step = true;   ///< tune the step multiplier during burn-in
    int weight_steps = 2;     ///< Langevin moves per cluster per sweep
    int max_clusters = 0;     ///< CRP truncation (0 = none)
    bool keep_trace = false;  ///< record the per-sweep trace (DpmBirlTrace)
    uint64_t seed = 1;
};

/** Per-sweep record after burn-in (with keep_trace) and acceptance rates. */
struct DpmBirlTrace {
    std::vector<int> clusters;        ///< number of clusters after each kept sweep
    std::vector<double> log_posterior;///< joint log posterior after each kept sweep
    Eigen::MatrixXd first_theta;      ///< K x kept sweeps: weights of demonstration 0's cluster
    double assignment_acceptance = 0.0; ///< over all sweeps
    double weight_acceptance = 0.0;     ///< after burn-in
    double step_multiplier = 1.0;       ///< m after tuning
    double seconds_per_sweep = 0.0;
};

struct DpmBirlResult {
    MultiTaskResult result; ///< the MAP sample
    DpmBirlTrace trace;
};

/** The joint log posterior (up to a constant independent of c and theta) of
 *  assignment @p c (values 0..D-1, every cluster used) and weights theta (K x D).
 *  Exposed for tests. */
Expected<double> dpm_birl_log_posterior(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const std::vector<int> &c, const Eigen::MatrixXd &theta,
                                        const DpmBirlOptions &options);

/** Log-likelihood sum_i log P(y_i | theta) of a set with its exact gradient
 *  (where the greedy policy is unique) when @p grad is non-null. */
Expected<double> dpm_birl_log_likelihood(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const Eigen::VectorXd &theta, double beta,
                                         Eigen::VectorXd *grad);

/** Runs the sampler. result.objective is the MAP log posterior divided by N. */
Expected<DpmBirlResult> dpm_birl_sample(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const DpmBirlOptions &options = {},
                                        const ProgressCallback &progress = {});

/** Maps MethodOptions onto DpmBirlOptions: seed; max_clusters (CRP
 *  truncation); max_iterations -> iterations (0 keeps the default); params
 *  "burn_in", "alpha", "beta", "prior_sigma", "weight_bound", "step_size",
 *  "adapt_step" (0 or 1), "weight_steps". */
Expected<DpmBirlOptions> dpm_birl_options_from(const MethodOptions &options);

} // namespace memtirl::learner::baselines

namespace memtirl::learner {
/** The registry's factory for "dpmbirl". */
std::unique_ptr<Method> make_dpm_birl_method();
} // namespace memtirl::learner
#endif
