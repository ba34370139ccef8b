// Structure-chosen solver for (I - gamma P_pi) V = r_pi.
#include "policy_eval.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/IterativeLinearSolvers>

extern "C" {
#include <umfpack.h>
}

namespace memtirl::learner::detail {

namespace {

// LU while UMFPACK's flop estimate stays below this many flops per nonzero of
// A (plus a floor so small problems never pay for an iteration). Measured on
// the test MDPs (docs/performance.md): banded and small problems estimate
// 10-200 flops per nonzero, random successors at 10^4 states about 10^5.
constexpr double kLuFlopsPerNonzero = 2000.0;
constexpr double kLuFlopsFloor = 2e7;
constexpr double kResidualFactor = 1e-13;
constexpr int kRefinements = 3;

double residual_inf(const Eigen::SparseMatrix<double> &A, const Eigen::VectorXd &b, const Eigen::VectorXd &x)
{
    return (b - A * x).lpNorm<Eigen::Infinity>();
}

// Frees UMFPACK's objects on every path.
struct Umf {
    void *symbolic = nullptr, *numeric = nullptr;
    ~Umf()
    {
        if (numeric)
            umfpack_di_free_numeric(&numeric);
        if (symbolic)
            umfpack_di_free_symbolic(&symbolic);
    }
};

Status lu_symbolic(const Eigen::SparseMatrix<double> &A, Umf &u, double *control, double *info)
{
    const int n = static_cast<int>(A.rows());
    int rc = umfpack_di_symbolic(n, n, A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr(), &u.symbolic, control,
                                 info);
    if (rc != UMFPACK_OK)
        return Status::error(ErrorCode::kNumerical, "UMFPACK could not analyse I - gamma P_pi");
    return Status::ok();
}

Expected<Eigen::VectorXd> lu_solve(const Eigen::SparseMatrix<double> &A, const Eigen::VectorXd &b, Umf &u,
                                   double *control, double *info)
{
    if (!u.symbolic) {
        Status st = lu_symbolic(A, u, control, info);
        if (!st)
            return st;
    }
    int rc = umfpack_di_numeric(A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr(), u.symbolic, &u.numeric, control,
                                info);
    if (rc != UMFPACK_OK)
        return Status::error(ErrorCode::kNumerical, "UMFPACK could not factorise I - gamma P_pi");
    Eigen::VectorXd x(A.rows());
    rc = umfpack_di_solve(UMFPACK_A, A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr(), x.data(), b.data(),
                          u.numeric, control, info);
    if (rc != UMFPACK_OK || !x.allFinite())
        return Status::error(ErrorCode::kNumerical, "UMFPACK solve failed");
    return x;
}

// BiCGSTAB with a Jacobi preconditioner (an incomplete LU cost more to build
// than it saved at 10^4 random states: 7 instead of 9 iterations), then iterative refinement on the residual; empty when
// the residual target is not met.
bool krylov_solve(const Eigen::SparseMatrix<double> &A, const Eigen::VectorXd &b, Eigen::VectorXd &x,
                  PolicySolveInfo &pi)
{
    Eigen::BiCGSTAB<Eigen::SparseMatrix<double>, Eigen::DiagonalPreconditioner<double>> solver;
    solver.setTolerance(1e-14);
    solver.setMaxIterations(std::max<int>(200, static_cast<int>(A.rows() / 10)));
    solver.compute(A);
    if (solver.info() != Eigen::Success)
        return false;
    x = solver.solve(b);
    pi.krylov_iterations += static_cast<int>(solver.iterations());
    const double bn = b.lpNorm<Eigen::Infinity>();
    for (int round = 0;; ++round) {
        if (!x.allFinite())
            return false;
        Eigen::VectorXd r = b - A * x;
        pi.residual = r.lpNorm<Eigen::Infinity>();
        if (pi.residual <= kResidualFactor * (bn + x.lpNorm<Eigen::Infinity>()))
            return true;
        if (round == kRefinements)
            return false;
        Eigen::VectorXd d = solver.solve(r);
        pi.krylov_iterations += static_cast<int>(solver.iterations());
        x += d;
    }
}

} // namespace

Expected<Eigen::VectorXd> solve_policy_system(const Eigen::SparseMatrix<double> &A, const Eigen::VectorXd &b,
                                              PolicySolver solver, PolicySolveInfo *info)
{
    PolicySolveInfo local;
    PolicySolveInfo &pi = info ? *info : local;
    pi = PolicySolveInfo();
    double control[UMFPACK_CONTROL], uinfo[UMFPACK_INFO];
    umfpack_di_defaults(control);
    Umf u;
    if (solver != PolicySolver::kKrylov) {
        Status st = lu_symbolic(A, u, control, uinfo);
        if (!st)
            return st;
        pi.lu_flops_estimate = uinfo[UMFPACK_FLOPS_ESTIMATE];
        const double budget = kLuFlopsFloor + kLuFlopsPerNonzero * static_cast<double>(A.nonZeros());
        if (solver == PolicySolver::kLu || pi.lu_flops_estimate <= budget) {
            pi.used = PolicySolver::kLu;
            Expected<Eigen::VectorXd> x = lu_solve(A, b, u, control, uinfo);
            if (x)
                pi.residual = residual_inf(A, b, *x);
            return x;
        }
        umfpack_di_free_symbolic(&u.symbolic);
        u.symbolic = nullptr;
    }
    Eigen::VectorXd x;
    pi.used = PolicySolver::kKrylov;
    if (krylov_solve(A, b, x, pi))
        return x;
    pi.used = PolicySolver::kLu; // the residual target was missed: exact LU
    Expected<Eigen::VectorXd> lx = lu_solve(A, b, u, control, uinfo);
    if (lx)
        pi.residual = residual_inf(A, b, *lx);
    return lx;
}

} // namespace memtirl::learner::detail
