/**
 * @file em_mlirl.hpp
 * @brief EM-MLIRL: expectation-maximisation over a fixed number of reward
 *        clusters with maximum-likelihood IRL in the M-step (Babes-Vroman,
 *        Marivate, Subramanian, Littman, "Apprenticeship learning about
 *        multiple intentions", ICML 2011).
 *
 * Model: demonstration y_i comes from cluster d with prior rho_d and
 *   log P(y_i | theta_d) = sum_t log pi_d(a_t | s_t),
 *   pi_d(a | s) = exp(beta Q_d(s,a)) / sum_a' exp(beta Q_d(s,a')),
 * Q_d the fixed point of the soft (log-sum-exp, temperature beta) discounted
 * Bellman backup of the reward theta_d . phi (boltzmann.hpp), as in MLIRL.
 * E-step: responsibilities z_{i,d} proportional to rho_d P(y_i | theta_d).
 * M-step: rho_d = mean_i z_{i,d}; each theta_d maximises
 *   [sum_i z_{i,d} log P(y_i | theta_d) - (l2 T / 2D) ||theta_d||^2] / sum_i z_{i,d} T_i
 * (T the total number of demonstration steps; dividing by the cluster's
 * steps makes it a per-step objective, so one set of L-BFGS settings serves
 * every data size) with its exact gradient, by mstep_iterations L-BFGS
 * iterations started at the previous theta_d: a generalised EM step, so
 *   J = sum_i log sum_d rho_d P(y_i | theta_d) - (l2 T / 2D) sum_d ||theta_d||^2
 * never falls. The weak penalty l2 is the one departure from pure maximum
 * likelihood: deterministic experts make the likelihood grow without bound
 * along the scale of theta (the Boltzmann policy tends to the greedy one),
 * and without it the weights reach norms in the thousands, where the soft
 * solve loses precision. It leaves the learned policies unchanged in the
 * settings tested (ILE is invariant to the scale of theta).
 * Initialisation: theta_d uniform in [-init_scale, init_scale]^K from the
 * seed, rho uniform; restarts with fresh draws, the highest mixture
 * penalised log-likelihood J kept. Each demonstration is assigned to its most responsible
 * cluster; clusters left with no demonstration are dropped from the result.
 */
#ifndef MEMTIRL_LEARNER_BASELINES_EM_MLIRL_HPP
#define MEMTIRL_LEARNER_BASELINES_EM_MLIRL_HPP

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/method.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner::baselines {

struct EmMlirlOptions {
    int clusters = 2;          ///< K, fixed
    double beta = 10.0;        ///< Boltzmann inverse temperature
    int restarts = 3;
    int em_iterations = 30;    ///< upper bound on EM iterations per restart
    int mstep_iterations = 10; ///< L-BFGS iterations per cluster per M-step
    double tolerance = 1e-6;   ///< stop EM when the log-likelihood gains less than this, relatively
    double init_scale = 0.5;   ///< half-width of the uniform initial weights
    double l2 = 1e-3;          ///< weak Gaussian penalty per demonstration step (see above)
    uint64_t seed = 1;
};

/** The mixture log-likelihood sum_i log sum_d rho_d P(y_i | theta_d) and,
 *  optionally, the responsibilities (N x D). theta is K x D. Exposed for tests. */
Expected<double> em_mlirl_log_likelihood(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const Eigen::MatrixXd &theta, const Eigen::VectorXd &rho,
                                         double beta, Eigen::MatrixXd *responsibilities);

/** The M-step objective of one cluster, sum_i w_i log P(y_i | theta), and its
 *  exact gradient (K) when @p grad is non-null. Exposed for the gradient test. */
Expected<double> em_mlirl_weighted_log_likelihood(const TabularMdp &mdp,
                                                  const std::vector<Trajectory> &demos,
                                                  const Eigen::VectorXd &weights,
                                                  const Eigen::VectorXd &theta, double beta,
                                                  Eigen::VectorXd *grad);

/** Runs EM-MLIRL. result.objective is J divided by N. */
Expected<MultiTaskResult> em_mlirl_learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const EmMlirlOptions &options = {},
                                         const ProgressCallback &progress = {});

/** Maps MethodOptions onto EmMlirlOptions: seed; max_iterations -> em_iterations
 *  (0 keeps the default); params "clusters" (default 2, at most max_clusters),
 *  "beta", "restarts", "mstep_iterations", "tolerance", "init_scale", "l2". */
Expected<EmMlirlOptions> em_mlirl_options_from(const MethodOptions &options);

} // namespace memtirl::learner::baselines

namespace memtirl::learner {
/** The registry's factory for "emmlirl". */
std::unique_ptr<Method> make_em_mlirl_method();
} // namespace memtirl::learner
#endif
