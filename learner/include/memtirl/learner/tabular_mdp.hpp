/**
 * @file tabular_mdp.hpp
 * @brief A generic tabular MDP with sparse transitions, stored as CSR over
 *        admissible (state, action) rows.
 *
 * Row r is one admissible pair (row_state[r], row_action[r]); the rows of
 * state s are [state_row_begin[s], state_row_begin[s+1]). P is rows x S,
 * row-major, one nonzero per outcome, columns strictly increasing within a
 * row. phi holds the features of each nonzero of P in storage order, i.e.
 * phi.row(j) = phi(s, a, s') of nonzero j; expected_phi.row(r) =
 * sum_s' P(s'|r) phi(r, s'). Nothing is dense in S x S or S x A x S.
 * A state without rows is absorbing with zero reward.
 */
#ifndef MEMTIRL_LEARNER_TABULAR_MDP_HPP
#define MEMTIRL_LEARNER_TABULAR_MDP_HPP

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "memtirl/learner/status.hpp"
#include "memtirl/onion_mdp.h"

extern "C" {
struct mdp_file;
}

namespace memtirl::learner {

using SparseRowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

struct TabularMdp {
    int num_states = 0;
    int num_actions = 0;
    int num_features = 0;
    double discount = 0.99; ///< for the infinite-horizon solvers and the ILE
    int horizon = 50;       ///< default trajectory length (steps)

    std::vector<int> state_row_begin; ///< S + 1 entries
    std::vector<int> row_state;       ///< rows
    std::vector<int> row_action;      ///< rows
    SparseRowMatrix P;                ///< rows x S
    Eigen::MatrixXd phi;              ///< nnz(P) x K, phi(s, a, s') per nonzero
    Eigen::MatrixXd expected_phi;     ///< rows x K
    Eigen::VectorXd start;            ///< S, sums to 1

    std::vector<std::string> state_names;   ///< empty or S
    std::vector<std::string> action_names;  ///< empty or A
    std::vector<std::string> feature_names; ///< empty or K

    int num_rows() const { return static_cast<int>(row_state.size()); }
    int num_nonzeros() const { return static_cast<int>(P.nonZeros()); }
    /** Row of (s, a), or -1 when a is not admissible in s (or out of range). */
    int row_of(int s, int a) const;
    /** Index of the nonzero of row r whose column is s_next, or -1. */
    int nonzero_of(int r, int s_next) const;

    /** Checks every invariant above (sizes, ranges, sorted columns,
     *  probabilities summing to 1 within 1e-9, finite values). */
    Status validate() const;
};

/** Builds a TabularMdp from the exported format (domain/mdp_file.h). Rows
 *  must be sorted by state then action; a repeated next state in one row is
 *  an error. */
Expected<TabularMdp> mdp_from_file(const struct mdp_file &file);

/** Reads and converts an exported JSON MDP file. */
Expected<TabularMdp> load_mdp(const std::string &path);

/** The onion-sorting MDP with start distribution om_start_distribution(mode)
 *  and per-action failure probabilities @p failures (nullptr: the paper's 0.05). */
Expected<TabularMdp> onion_mdp(int start_mode, double discount = 0.99, int horizon = 50,
                               const om_params_t *failures = nullptr);

/** Replaces the start distribution (S entries, non-negative, summing to 1 within 1e-9). */
Status set_start(TabularMdp &mdp, const Eigen::VectorXd &start);

/** Checks that theta has num_features finite entries. */
Status check_theta(const TabularMdp &mdp, const Eigen::VectorXd &theta);

} // namespace memtirl::learner
#endif
