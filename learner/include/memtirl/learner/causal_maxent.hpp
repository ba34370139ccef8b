/**
 * @file causal_maxent.hpp
 * @brief The maximum causal entropy (MCE) likelihood of demonstrations
 *        (Ziebart 2010) and its exact gradient.
 *
 * For steps-to-go k = 1..K (k = T - t for a demonstration of T steps):
 *   Q^k(s,a) = theta . expected_phi(s,a) + gamma sum_s' P(s'|s,a) V^{k-1}(s'),
 *   V^k(s) = log sum_a exp Q^k(s,a),  V^0 = 0,  pi^k(a|s) = exp(Q^k - V^k).
 * log P_theta(y) = sum_t log pi^{T-t}(a_t|s_t) + (dynamics terms independent of theta).
 * Unlike the trajectory-level distribution (TrajectoryMaxEnt), the reward
 * cannot make lucky outcomes more likely: only action choices carry evidence.
 *
 * gradient(w) is the exact gradient of sum_i w_i log P_theta(y_i), by reverse
 * mode through the soft Bellman recursion (docs/memtirl.md): one pass over
 * k = K..1 that propagates the expected visitation forward from the
 * demonstrations' weighted (state, steps-to-go) counts. It equals
 * sum_i w_i (fbar_i - E_theta[fbar | s0_i]) plus the exact correction for the
 * sampled outcomes, so central finite differences match it to round-off.
 */
#ifndef MEMTIRL_LEARNER_CAUSAL_MAXENT_HPP
#define MEMTIRL_LEARNER_CAUSAL_MAXENT_HPP

#include <vector>

#include <Eigen/Dense>

#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace memtirl::learner {

/** Which likelihood of a demonstration MaxEnt IRL and ME-MTIRL maximise. */
enum class LikelihoodModel {
    kCausal,    ///< maximum causal entropy (CausalMaxEnt), the default
    kTrajectory ///< trajectory-level MaxEnt of Ziebart 2008 (TrajectoryMaxEnt)
};

class CausalMaxEnt {
public:
    /** @p discount in (0, 1]: 1 is the undiscounted finite-horizon model.
     *  Keeps a reference to @p mdp and a transposed copy of its P, so the MDP
     *  must outlive the object and keep its transitions. */
    explicit CausalMaxEnt(const TabularMdp &mdp, double discount = 1.0);

    /** Validates and stores the demonstrations (their rows per step). */
    Status prepare(const std::vector<Trajectory> &demos);

    /** Soft value iteration for theta over the longest demonstration. */
    Status backward(const Eigen::VectorXd &theta);

    /** log P_theta(y_i) without dynamics terms, per demonstration. */
    Eigen::VectorXd log_likelihoods() const;

    /** Exact d/dtheta of sum_i w_i log P_theta(y_i) at the last backward(). */
    Eigen::VectorXd gradient(const Eigen::VectorXd &w);

    /** Exact d/dtheta of sum_i sum_t w[i][t] log pi^{T_i-t}(a_t|s_t) at the last
     *  backward(): the same reverse pass with one weight per step (w[i] has
     *  steps(i) entries). Used by likelihoods built on the per-step policy,
     *  such as ME-MTIRL's noise-aware one. */
    Eigen::VectorXd gradient_per_step(const std::vector<Eigen::VectorXd> &w);

    /** log pi^{T_i-t}(a_t|s_t) for every step t of demonstration i at the last backward(). */
    Eigen::VectorXd step_log_policy(int i) const;

    /** Row (state-action pair) of every step of demonstration i. */
    const std::vector<int> &demo_rows(int i) const { return rows_[i]; }

    int num_demos() const { return static_cast<int>(steps_.size()); }
    int max_steps() const { return max_steps_; }

private:
    const TabularMdp *mdp_;
    double discount_;
    int max_steps_ = 0;
    std::vector<int> steps_;              ///< per demo
    std::vector<std::vector<int>> rows_;  ///< per demo, row of each step
    Eigen::MatrixXd log_pi_;              ///< rows x (K+1), column k = log pi^k
    Eigen::MatrixXd pi_;                  ///< rows x (K+1), column k = pi^k
    // The demonstrations' distinct (steps-to-go, row) cells, sorted by k then
    // row: cell_begin_[k] .. cell_begin_[k+1] are those of k; cell_of_[i][t]
    // is the cell of step t of demo i. The reverse pass touches only these
    // instead of a dense rows x (K+1) count table.
    std::vector<int> cell_begin_, cell_row_;
    std::vector<std::vector<int>> cell_of_;
    std::vector<double> cell_count_;      ///< weight per cell, scratch
    std::vector<int> multi_states_;       ///< states with two or more rows
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> pt_; ///< P by columns (gather for P^T)
    Eigen::VectorXd adj_q_, adj_v_, state_count_, total_;
    Eigen::VectorXd q_, mx_, acc_, la_;   ///< backward scratch

    void index_cells();
    Eigen::VectorXd reverse_pass(); ///< gradient from cell_count_

};

} // namespace memtirl::learner
#endif
