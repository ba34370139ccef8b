/**
 * @file boltzmann.hpp
 * @brief The Boltzmann-policy machinery both baselines share: the soft
 *        (log-sum-exp) discounted Bellman fixed point of EM-MLIRL, the optimal
 *        (hard) Q* of DPM-BIRL, the Boltzmann log-policy over either, and the
 *        exact derivatives of all three with respect to the reward weights.
 *
 * Rewards are linear in the row features: R(r) = theta . expected_phi(r).
 * Demonstration likelihoods ignore the dynamics term (equal for every reward):
 *   log P(y | theta) = sum_t log pi_theta(a_t | s_t),
 *   pi_theta(a | s) = exp(beta Q(s,a)) / sum_a' exp(beta Q(s,a')).
 * A demonstration therefore enters only through its count of each admissible
 * (state, action) row, and a set of demonstrations through a counts matrix
 * (demonstrations x rows): log-likelihoods are counts * log_pi and gradients
 * weights^T * dlog_pi.
 *
 * Derivatives (both exact, by one sparse LU of an S x S system, UMFPACK):
 *  - soft: V(s) = (1/beta) log sum_a exp(beta Q(s,a)), Q = R + gamma P V, so
 *    dV = Pi (dR + gamma P dV) with Pi the S x rows matrix of pi: dV/dtheta
 *    solves (I - gamma Pi P) X = Pi expected_phi.
 *  - hard: Q* = R + gamma P V*, V* = Q* of the greedy row; where the greedy
 *    policy is unique, dV*(s)/dtheta = psi(s), the policy's discounted feature
 *    expectations, solving (I - gamma P_pi) psi = expected_phi_pi.
 * In both, dQ/dtheta = expected_phi + gamma P dV/dtheta and
 *   dlog_pi(r)/dtheta = beta (dQ(r) - sum_{r' of s(r)} pi(r') dQ(r')).
 */
#ifndef MEMTIRL_LEARNER_BASELINES_BOLTZMANN_HPP
#define MEMTIRL_LEARNER_BASELINES_BOLTZMANN_HPP

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/trajectory.h"

#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner::baselines {

/** Which Bellman backup defines Q. */
enum class Backup {
    kSoft,    ///< log-sum-exp at temperature beta (EM-MLIRL / MLIRL)
    kOptimal  ///< hard max, Q* (DPM-BIRL)
};

/** Q, V, the Boltzmann log-policy and (optionally) their derivatives for one theta. */
struct BoltzmannSolution {
    Eigen::VectorXd q;        ///< rows
    Eigen::VectorXd v;        ///< S (0 for states without rows)
    Eigen::VectorXd log_pi;   ///< rows, log of the Boltzmann policy at beta over q
    Eigen::MatrixXd dq;       ///< rows x K, dQ/dtheta (only when asked)
    Eigen::MatrixXd dlog_pi;  ///< rows x K, d log pi / dtheta (only when asked)
    std::vector<int> greedy;  ///< S, greedy row per state (-1 none); also the warm start
    int iterations = 0;       ///< policy-iteration steps used
};

/**
 * Solves the backup for @p theta at inverse temperature @p beta > 0 by policy
 * iteration with exact sparse evaluation (Newton's method on the soft Bellman
 * equation for kSoft), warm-started from @p out when it already holds a
 * solution of the same MDP. With @p gradient, also fills dq and dlog_pi.
 * The discount is mdp.discount, in (0, 1); or 1 with mdp.horizon = H >= 1,
 * the finite-horizon model: backward induction from V_0 = 0 gives the
 * time-varying policy, and q, log_pi, dq and dlog_pi are time-expanded,
 * H * rows entries with index (k - 1) * rows + r for k steps to go (v is V_H,
 * greedy that of Q_H). row_counts uses the same layout, so the products
 * below keep their meaning.
 */
Status solve_boltzmann(const TabularMdp &mdp, const Eigen::VectorXd &theta, double beta,
                       Backup backup, bool gradient, BoltzmannSolution &out);

/** Counts of each admissible row in each demonstration (demonstrations x rows;
 *  with discount 1, demonstrations x (horizon * rows): step t of a
 *  demonstration of T steps counts in block T - t - 1, i.e. with T - t steps
 *  to go, as in the causal MaxEnt likelihood); validates every demonstration
 *  against the MDP (and, with discount 1, that none is longer than the horizon). */
Expected<Eigen::MatrixXd> row_counts(const TabularMdp &mdp, const std::vector<Trajectory> &demos);

/** Per-demonstration log-likelihoods under a solution: counts * log_pi. */
Eigen::VectorXd demo_log_likelihoods(const Eigen::MatrixXd &counts, const BoltzmannSolution &sol);

/** A seeded generator for the baselines, on the domain's xoshiro-style RNG so
 *  results are identical across standard libraries. */
class Random {
public:
    explicit Random(uint64_t seed);
    double uniform();              ///< [0, 1)
    double normal();               ///< standard normal (Box-Muller)
    int below(int n);              ///< uniform in [0, n), n > 0
    /** Index drawn with probability proportional to non-negative @p w. */
    int categorical(const Eigen::VectorXd &w);

private:
    om_rng_t rng_;
    bool have_spare_ = false;
    double spare_ = 0.0;
};

/** log sum exp of a vector (-inf for an empty or all -inf vector). */
double log_sum_exp(const Eigen::VectorXd &x);

} // namespace memtirl::learner::baselines
#endif
