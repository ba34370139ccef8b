/**
 * @file memtirl.hpp
 * @brief Maximum Entropy Multi-Task IRL (ME-MTIRL, Arora, Banerjee, Doshi).
 *
 * Maximises, over per-cluster rewards theta_d and soft assignments v_{.,i}
 * on the simplex (docs/memtirl.md derives it from the paper's Lagrangian):
 *   J = (1/N) sum_i sum_d v_{d,i} log P_{theta_d}(y_i)
 *       + lambda sum_d pi_d log pi_d  -  sum_d ||theta_d||^2 / (2 sigma^2 N),
 *   pi_d = (1/N) sum_i v_{d,i},
 * with log P_theta the maximum causal entropy likelihood (CausalMaxEnt,
 * default) or the trajectory-level one (TrajectoryMaxEnt).
 *   dJ/dtheta_d = (1/N) sum_i v_{d,i} dlog P_{theta_d}(y_i)/dtheta - theta_d / (sigma^2 N)
 *   (trajectory-level: (1/N) sum_i v_{d,i} (f_i - E_d[f | s0_i]) - theta_d / (sigma^2 N))
 *   dJ/dv_{d,i} = (1/N) [log P_{theta_d}(y_i) + lambda (log pi_d + 1)]
 * theta: L-BFGS per cluster (the theta-part is concave for fixed v); v:
 * exponentiated-gradient (mirror) ascent per demonstration; clusters whose
 * mass N pi_d falls below prune_mass are removed. The number of behaviours is
 * learned from max_clusters down; seeded restarts.
 *
 * Selection of the number of behaviours (docs/memtirl.md, section 11):
 *  - kEvidence (default): lambda = 1 (J is then the classification
 *    log-likelihood of a finite mixture), a noise-aware per-step likelihood
 *    (1 - eps_d) pi_theta(a|s) + eps_d / |A(s)| with eps_d learned per cluster,
 *    and removal moves and restarts compare the log posterior of the
 *    clustering under a Dirichlet-process mixture (concentration alpha):
 *      (1/N) [sum_i sum_d v_{d,i} log P_d(y_i) + sum_d log prior(x_d)
 *             + sum_d -(1/2) log det(I + S H_d S) + log CRP_alpha(N pi)],
 *    each cluster's weights integrated out by Laplace under its Gaussian
 *    prior S^2 (H_d: Hessian of its weighted log-likelihood, by central
 *    differences of the exact gradient) and, with marginal (default), each
 *    demonstration's assignment integrated out: sum_i log sum_d pi_d P_d(y_i)
 *    in place of the classification term (section 11.3a);
 *  - kLambda: the first version; removal moves and restarts compare J.
 */
#ifndef MEMTIRL_LEARNER_MEMTIRL_HPP
#define MEMTIRL_LEARNER_MEMTIRL_HPP

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

/** How the number of behaviours is chosen (docs/memtirl.md, section 11). */
enum class MemtirlSelection {
    /** The first version: lambda-weighted minimum-entropy term, noise-free
     *  likelihood, no parameter cost (lambda tuned on noise-free experts). */
    kLambda = 0,
    /** Default: the continuous ascent on J with lambda = 1 (the classification
     *  likelihood), a noise-aware likelihood (each step a mixture of the
     *  MaxEnt policy and, with a learned per-cluster probability epsilon, a
     *  uniform admissible action); the number of clusters is chosen by the
     *  Dirichlet-process posterior of the clustering (CRP prior, each
     *  cluster's weights integrated out by Laplace). */
    kEvidence = 1,
};

struct MemtirlOptions {
    int max_clusters = 6;
    MemtirlSelection selection = MemtirlSelection::kEvidence;
    /** kEvidence with the causal likelihood: learn a per-cluster noise level (the
     *  parameter vector of a cluster is then [theta; logit epsilon]). */
    bool noise = true;
    double noise_prior_mean = -4.0;  ///< Gaussian prior on logit epsilon: mean (epsilon ~ 0.018)
    double noise_prior_sigma = 2.0;  ///< and standard deviation
    /** kEvidence: concentration of the Dirichlet process whose partition
     *  probability prices the clustering (DPM-BIRL's published default). */
    double alpha = 1.0;
    /** kEvidence: score each demonstration's assignment integrated out (the
     *  mixture likelihood sum_i log sum_d pi_d P_d(y_i)) instead of at its
     *  chosen cluster (the classification likelihood); docs/memtirl.md 11.3a. */
    bool marginal = true;
    double lambda = 1.0;          ///< weight of the minimum-entropy term (per demonstration)
    double prior_sigma = 3.0;     ///< Gaussian prior on every weight; <= 0 = none
    double v_step = 2.0;          ///< mirror-ascent step on v (per unit of dJ/dv times N)
    int restarts = 3;
    uint64_t seed = 1;
    int max_outer_iterations = 200;
    int theta_iterations = 30;    ///< L-BFGS iterations per cluster per outer iteration
    double gradient_tolerance = 1e-5; ///< on ||dJ/dtheta||_inf
    double assignment_tolerance = 1e-6; ///< on max |v_new - v|
    double objective_tolerance = 1e-6;  ///< relative rise of J per iteration, with the hard assignment fixed
    double prune_mass = 0.5;      ///< remove a cluster once N pi_d < prune_mass demonstrations
    LikelihoodModel likelihood = LikelihoodModel::kCausal;
};

/** J and, optionally, its exact gradients for theta (K x D) and v (D x N,
 *  columns on the simplex). Exposed for tests and diagnostics. With the
 *  noise-aware likelihood (kEvidence, noise, causal) theta may have K + 1 rows, the
 *  last being each cluster's logit epsilon (K rows: logit epsilon at its
 *  prior mean); grad_theta then has the shape of theta. */
Expected<double> memtirl_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                   const Eigen::MatrixXd &theta, const Eigen::MatrixXd &v,
                                   const MemtirlOptions &options, Eigen::MatrixXd *grad_theta,
                                   Eigen::MatrixXd *grad_v);

/** Runs ME-MTIRL. result.objective is the score that chose the result (J with
 *  kLambda, the Dirichlet-process posterior score of docs/memtirl.md
 *  section 11 with kEvidence); result.gradient_norm is ||dJ/dtheta||_inf. */
Expected<MultiTaskResult> memtirl_learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const MemtirlOptions &options = {},
                                        const ProgressCallback &progress = {});

/** The score memtirl_learn compares (J, or the evidence score), per
 *  demonstration, of a given hard partition (assignment[i] = cluster of
 *  demonstration i, clusters 0..D-1 all used), each cluster's parameters
 *  fitted to its demonstrations. Tells a search failure (the true partition
 *  scores higher than the result) from the criterion's preference. */
Expected<double> memtirl_partition_score(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const std::vector<int> &assignment, const MemtirlOptions &options = {});

/** Maps MethodOptions (seed, max_clusters, max_iterations, params "lambda",
 *  "prior_sigma", "v_step", "restarts", "theta_iterations", "prune_mass",
 *  "gradient_tolerance", "assignment_tolerance", "objective_tolerance",
 *  "likelihood" (0 causal, 1 trajectory), "selection" (0 lambda, 1 evidence),
 *  "noise" (0/1), "noise_prior_mean", "noise_prior_sigma", "alpha", "marginal" (0/1)) onto MemtirlOptions. */
Expected<MemtirlOptions> memtirl_options_from(const MethodOptions &options);

/** What an incremental update starts from: the previous model. */
struct MemtirlWarmStart {
    /** K x D reward weights of the previous model's behaviours, or (K+1) x D
     *  with each cluster's logit noise level (K rows: the prior mean). */
    Eigen::MatrixXd theta;
    /** Per demonstration: its behaviour in the previous model (0..D-1), or -1
     *  for one the previous model did not see. */
    std::vector<int> assignment;
    /** Split candidates tried per update (each one converge of the ascent):
     *  the bound on the extra work that lets a new behaviour be found. */
    int split_tries = 1;
    /** Run the cluster-removal moves in any case; when false they run only
     *  if the update changed the partition of the demonstrations the
     *  previous model saw (or a split was kept). */
    bool removal_moves = true;
};

/** What memtirl_learn_warm did, for status and tests. */
struct MemtirlWarmReport {
    int splits_tried = 0;
    int splits_accepted = 0;  ///< 0 or 1: the best split, when it beat the warm state
    double warm_score = 0.0;  ///< score of the converged warm state before any split
    bool removal_ran = false; ///< the removal moves ran on the warm state
};

/**
 * Incremental ME-MTIRL (docs/learner-daemon.md, "Incremental mode"): converges
 * the ascent over all of @p demos from the previous model (its weights, its
 * assignment of the demonstrations it saw, new ones to the behaviour that
 * explains them best), runs the removal moves (a behaviour is removed only
 * when the Dirichlet-process evidence of the clustering rises; see
 * removal_moves), then screens up to warm.split_tries new clusters seeded
 * from the demonstrations the model explains worst (a few outer iterations
 * each), converges the best one that raises the evidence and keeps it if it
 * still does.
 * options.restarts and options.seed are not used (no random restart).
 */
Expected<MultiTaskResult> memtirl_learn_warm(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                             const MemtirlOptions &options, const MemtirlWarmStart &warm,
                                             const ProgressCallback &progress = {},
                                             MemtirlWarmReport *report = nullptr);

} // namespace memtirl::learner
#endif
