// The linear solve of exact policy evaluation, (I - gamma P_pi) V = r_pi,
// with the solver chosen by the matrix's structure (private header;
// docs/performance.md, "Exact policy evaluation").
#ifndef MEMTIRL_LEARNER_POLICY_EVAL_HPP
#define MEMTIRL_LEARNER_POLICY_EVAL_HPP

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "memtirl/learner/status.hpp"

namespace memtirl::learner::detail {

enum class PolicySolver { kAuto, kLu, kKrylov };

struct PolicySolveInfo {
    PolicySolver used = PolicySolver::kAuto; ///< kLu or kKrylov
    double lu_flops_estimate = 0.0;          ///< UMFPACK's symbolic estimate
    int krylov_iterations = 0;               ///< BiCGSTAB iterations, all rounds
    double residual = 0.0;                   ///< max |b - A V| of the answer
};

/** Solves A V = b for A = I - gamma P_pi (column-major, compressed, an
 *  M-matrix with row sums >= 1 - gamma). kAuto: sparse LU (UMFPACK) while
 *  its estimated cost stays within a small multiple of nnz(A), else BiCGSTAB
 *  with a Jacobi preconditioner to the residual
 *  max|b - A V| <= 1e-13 (max|b| + max|V|), falling back to LU if that is not
 *  reached. kLu / kKrylov force one (tests; kKrylov still falls back). */
Expected<Eigen::VectorXd> solve_policy_system(const Eigen::SparseMatrix<double> &A, const Eigen::VectorXd &b,
                                              PolicySolver solver = PolicySolver::kAuto,
                                              PolicySolveInfo *info = nullptr);

} // namespace memtirl::learner::detail
#endif
