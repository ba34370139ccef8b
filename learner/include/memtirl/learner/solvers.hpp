/**
 * @file solvers.hpp
 * @brief Exact sparse solvers on a TabularMdp: hard value iteration, exact
 *        policy evaluation (UMFPACK), soft (maximum causal entropy) value
 *        iteration, the forward visitation pass, and the trajectory-level
 *        maximum-entropy distribution of Ziebart et al. (2008) that MaxEnt IRL
 *        and ME-MTIRL learn with.
 *
 * Rewards are linear: r(s, a, s') = theta . phi(s, a, s'); the expected reward
 * of a row is theta . expected_phi(r). Greedy choices break ties towards the
 * lowest action index (values within 1e-9 relative count as equal), so every
 * policy here is deterministic for given inputs.
 */
#ifndef MEMTIRL_LEARNER_SOLVERS_HPP
#define MEMTIRL_LEARNER_SOLVERS_HPP

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

namespace memtirl::learner {

/** theta . expected_phi(r) for every row. theta must have K entries. */
Eigen::VectorXd row_rewards(const TabularMdp &mdp, const Eigen::VectorXd &theta);

/** A deterministic policy: one action per state, -1 where none is admissible. */
using Policy = std::vector<int>;

struct ValueFunction {
    Eigen::VectorXd V;  ///< S
    Eigen::VectorXd Q;  ///< rows
    Policy policy;      ///< greedy w.r.t. Q
    int iterations = 0; ///< sweeps (value iteration) or improvements (policy iteration)
    double residual = 0.0; ///< last max |V_new - V|
};

/** Optimal finite-horizon (undiscounted when discount = 1) values and policies.
 *  Column k of V is the optimal value with k steps to go (column 0 = 0);
 *  policy[k-1] and column k-1 of Q are the greedy action and Q with k steps to
 *  go, so a trajectory of T steps uses policy[T-1-t] at time t. */
struct FiniteHorizonSolution {
    Eigen::MatrixXd V; ///< S x (steps+1)
    Eigen::MatrixXd Q; ///< rows x steps
    std::vector<Policy> policy;
};

/** Backward induction over @p steps steps with discount @p discount in (0, 1]. */
Expected<FiniteHorizonSolution> finite_horizon_optimal(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                                       int steps, double discount = 1.0);

/** Value with policy.size() steps to go of the time-varying deterministic
 *  policy (policy[k-1] acts with k steps to go) under theta. */
Expected<Eigen::VectorXd> evaluate_finite_horizon(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                                  const std::vector<Policy> &policy,
                                                  double discount = 1.0);

/** Discounted hard value iteration (mdp.discount < 1) until the sup-norm
 *  change is below @p tolerance. */
Expected<ValueFunction> value_iteration(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                        double tolerance = 1e-10, int max_iterations = 1000000);

/** Exact value of a deterministic policy under theta: solves
 *  (I - gamma P_pi) V = r_pi by sparse LU (UMFPACK) while UMFPACK's symbolic
 *  flop estimate stays within 2e7 + 2000 nnz, else by BiCGSTAB (Jacobi
 *  preconditioner) to max|r_pi - (I - gamma P_pi) V| <= 1e-13 (max|r_pi| +
 *  max|V|), falling back to LU if that residual is not reached (so V is within
 *  that residual / (1 - gamma) of the exact value). With mdp.discount = 1 the
 *  value is the undiscounted sum over mdp.horizon steps of the stationary policy. */
Expected<Eigen::VectorXd> evaluate_policy(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                          const Policy &policy);

/** The optimal deterministic policy: value iteration, then policy iteration
 *  with exact evaluation until the greedy policy is stable, so V is exact.
 *  With mdp.discount = 1 (finite horizon): backward induction over
 *  mdp.horizon steps; V and Q are those with mdp.horizon steps to go and policy
 *  is the first step's (a stationary table cannot hold the whole
 *  time-varying policy; finite_horizon_optimal gives it). */
Expected<ValueFunction> optimal_policy(const TabularMdp &mdp, const Eigen::VectorXd &theta);

/** int8 table (one action per state, -1 none); fails if S or A exceed int8/limits. */
Expected<std::vector<int8_t>> policy_table(const TabularMdp &mdp, const Policy &policy);

/** Soft (maximum causal entropy) value iteration.
 *  Q_t(s,a) = r(s,a) + gamma sum_s' P V_{t+1}(s'), V_t(s) = log sum_a exp Q_t(s,a),
 *  pi_t(a|s) = exp(Q_t(s,a) - V_t(s)). */
struct SoftValueResult {
    /** Finite horizon: S x (T+1), column t = V_t, V_T = 0. Discounted: S x 1. */
    Eigen::MatrixXd V;
    /** Finite horizon: rows x T, column t = log pi_t. Discounted: rows x 1. */
    Eigen::MatrixXd log_policy;
    int iterations = 0;
    double residual = 0.0;
};

/** Finite-horizon soft VI over @p steps steps with discount @p discount (1 = none). */
Expected<SoftValueResult> soft_value_iteration(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                               int steps, double discount = 1.0);

/** Infinite-horizon discounted soft VI (mdp.discount < 1) to sup-norm @p tolerance. */
Expected<SoftValueResult> soft_value_iteration_discounted(const TabularMdp &mdp,
                                                          const Eigen::VectorXd &theta,
                                                          double tolerance = 1e-10,
                                                          int max_iterations = 1000000);

struct Visitation {
    Eigen::VectorXd state;    ///< S: sum over t = 0..T-1 of P(s_t = s)
    Eigen::VectorXd row;      ///< rows: sum over t of P(s_t, a_t)
    Eigen::VectorXd features; ///< K: expected feature counts sum_t E[phi(s_t,a_t,s_{t+1})]
};

/** Forward pass of a (possibly time-varying) stochastic policy given as
 *  log-probabilities per row (columns = time steps; one column = stationary)
 *  from the start distribution @p start for @p steps steps. */
Expected<Visitation> forward_visitation(const TabularMdp &mdp, const Eigen::MatrixXd &log_policy,
                                        const Eigen::VectorXd &start, int steps);

/**
 * The trajectory-level maximum-entropy distribution over trajectories of a
 * fixed number of steps T (Ziebart et al. 2008):
 *   P_theta(y) = prod_t P(s_{t+1}|s_t,a_t) exp(theta . f(y)) / Z_theta(s_0),
 * conditioned on the start state. The backward pass computes the partition
 * W_k(s) (k steps to go) in scaled form (one log scale per k), the forward pass
 * the exact expected features from any non-negative start weights. Everything
 * is exact (no sampling); cost is O(nnz) per step. Not thread-safe per object;
 * use one object per thread.
 */
class TrajectoryMaxEnt {
public:
    explicit TrajectoryMaxEnt(const TabularMdp &mdp);

    /** Backward pass for theta and every k = 0..max_steps. */
    Status backward(const Eigen::VectorXd &theta, int max_steps);

    /** log Z_theta(s) for trajectories of @p steps steps (<= max_steps). */
    double log_partition(int s, int steps) const;

    /** theta . f(y) - log Z_theta(s_0): log P_theta(y) without the dynamics term. */
    double log_likelihood(const Eigen::VectorXd &features, int start_state, int steps) const;

    /** sum_s w(s) E_theta[f | s_0 = s] for trajectories of @p steps steps.
     *  Optionally also the per-nonzero expected transition counts (nnz),
     *  scaled the same way. */
    Eigen::VectorXd expected_features(const Eigen::VectorXd &start_weights, int steps,
                                      Eigen::VectorXd *nonzero_counts = nullptr);

    int max_steps() const { return max_steps_; }
    const TabularMdp &mdp() const { return *mdp_; }

private:
    const TabularMdp *mdp_;
    int max_steps_ = -1;
    Eigen::VectorXd theta_;
    Eigen::VectorXd weight_;       ///< nnz: P_j exp(theta . phi_j)
    Eigen::MatrixXd scaled_w_;     ///< S x (max_steps+1): W_k / exp(log_scale_k)
    Eigen::VectorXd log_scale_;    ///< max_steps+1
    Eigen::VectorXd occupancy_;    ///< nnz scratch
    Eigen::VectorXd d_, d_next_, u_;
    std::vector<int> nz_state_;    ///< state of the row of each nonzero
};

} // namespace memtirl::learner
#endif
