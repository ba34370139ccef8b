#include <gtest/gtest.h>

#include "memtirl/learner/lbfgs.hpp"

using namespace memtirl::learner;

TEST(Lbfgs, MaximisesNegativeRosenbrock)
{
    LbfgsFunction f = [](const Eigen::VectorXd &x, Eigen::VectorXd &g) {
        double a = 1.0 - x(0), b = x(1) - x(0) * x(0);
        g.resize(2);
        g(0) = -(-2.0 * a - 400.0 * x(0) * b);
        g(1) = -(200.0 * b);
        return -(a * a + 100.0 * b * b);
    };
    Eigen::VectorXd x(2);
    x << -1.2, 1.0;
    LbfgsOptions o;
    o.max_iterations = 500;
    o.gradient_tolerance = 1e-9;
    o.relative_tolerance = 0.0;
    LbfgsResult r = lbfgs_maximize(f, x, o);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(x(0), 1.0, 1e-6);
    EXPECT_NEAR(x(1), 1.0, 1e-6);
    EXPECT_LT(r.gradient_norm, 1e-9);
}
