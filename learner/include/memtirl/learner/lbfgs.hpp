/**
 * @file lbfgs.hpp
 * @brief Limited-memory BFGS maximiser with a backtracking line search that
 *        enforces the Armijo condition (and skips curvature pairs that
 *        violate s.y > 0, so the inverse-Hessian estimate stays positive).
 */
#ifndef MEMTIRL_LEARNER_LBFGS_HPP
#define MEMTIRL_LEARNER_LBFGS_HPP

#include <functional>

#include <Eigen/Dense>

namespace memtirl::learner {

struct LbfgsOptions {
    int memory = 8;
    int max_iterations = 200;
    double gradient_tolerance = 1e-6; ///< stop when ||g||_inf < tolerance
    double relative_tolerance = 1e-12; ///< stop when the objective stops improving relatively
    int max_line_search = 40;
};

struct LbfgsResult {
    double value = 0.0;
    double gradient_norm = 0.0; ///< ||g||_inf at the result
    int iterations = 0;
    int evaluations = 0;
    bool converged = false;     ///< gradient or relative tolerance met
};

/** f(x, grad) returns the objective to MAXIMISE and writes its gradient;
 *  a non-finite value is treated as "step too long". x is updated in place. */
using LbfgsFunction = std::function<double(const Eigen::VectorXd &x, Eigen::VectorXd &grad)>;

LbfgsResult lbfgs_maximize(const LbfgsFunction &f, Eigen::VectorXd &x, const LbfgsOptions &options);

} // namespace memtirl::learner
#endif
