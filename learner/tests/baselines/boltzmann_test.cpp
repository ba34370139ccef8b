#include <cmath>

#include <gtest/gtest.h>

#include "memtirl/learner/baselines/boltzmann.hpp"
#include "memtirl/learner/solvers.hpp"
#include "test_support.hpp"

namespace memtirl::learner::baselines {
namespace {

using testing::default_thetas;
using testing::tiny_mdp;

TabularMdp onion() {
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    EXPECT_TRUE(m.has_value()) << m.error();
    return *m;
}

Eigen::VectorXd random_theta(int K, uint64_t seed, double scale) {
    Random rng(seed);
    Eigen::VectorXd th(K);
    for (int k = 0; k < K; ++k) th[k] = scale * (2.0 * rng.uniform() - 1.0);
    return th;
}

TEST(Boltzmann, SoftFixedPointSatisfiesTheBellmanEquation) {
    const TabularMdp mdp = onion();
    for (double beta : {1.0, 10.0}) {
        const Eigen::VectorXd th = random_theta(mdp.num_features, 3, 0.5);
        BoltzmannSolution sol;
        ASSERT_TRUE(solve_boltzmann(mdp, th, beta, Backup::kSoft, false, sol));
        const Eigen::VectorXd R = mdp.expected_phi * th;
        const Eigen::VectorXd q = R + mdp.discount * (mdp.P * sol.v);
        EXPECT_LT((q - sol.q).lpNorm<Eigen::Infinity>(), 1e-9);
        for (int s = 0; s < mdp.num_states; ++s) {
            const int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
            if (b == e) continue;
            const Eigen::VectorXd bq = beta * sol.q.segment(b, e - b);
            EXPECT_NEAR(sol.v[s], log_sum_exp(bq) / beta, 1e-9) << "state " << s;
            EXPECT_NEAR(sol.log_pi.segment(b, e - b).array().exp().sum(), 1.0, 1e-12);
        }
    }
}

// Weights in the thousands (where unpenalised maximum likelihood drifts) put
// the Newton residual on the rounding floor of the sparse solve; the solver
// must still return the fixed point rather than fail.
TEST(Boltzmann, SoftSolveConvergesForVeryLargeWeights) {
    const TabularMdp mdp = onion();
    for (const Eigen::VectorXd &th : default_thetas()) {
        BoltzmannSolution sol;
        const Eigen::VectorXd big = 1e4 * th;
        ASSERT_TRUE(solve_boltzmann(mdp, big, 10.0, Backup::kSoft, true, sol));
        const Eigen::VectorXd q = mdp.expected_phi * big + mdp.discount * (mdp.P * sol.v);
        EXPECT_LT((q - sol.q).lpNorm<Eigen::Infinity>(), 1e-8 * sol.v.lpNorm<Eigen::Infinity>());
        EXPECT_TRUE(sol.dlog_pi.allFinite());
    }
}

TEST(Boltzmann, SoftAtUnitTemperatureMatchesTheLearnersSoftValueIteration) {
    const TabularMdp mdp = onion();
    const Eigen::VectorXd th = random_theta(mdp.num_features, 5, 0.5);
    BoltzmannSolution sol;
    ASSERT_TRUE(solve_boltzmann(mdp, th, 1.0, Backup::kSoft, false, sol));
    Expected<SoftValueResult> ref = soft_value_iteration_discounted(mdp, th, 1e-12);
    ASSERT_TRUE(ref.has_value()) << ref.error();
    EXPECT_LT((ref->V.col(0) - sol.v).lpNorm<Eigen::Infinity>(), 1e-7);
    EXPECT_LT((ref->log_policy.col(0) - sol.log_pi).lpNorm<Eigen::Infinity>(), 1e-7);
}

TEST(Boltzmann, OptimalMatchesTheLearnersOptimalPolicy) {
    const TabularMdp mdp = onion();
    for (const Eigen::VectorXd &th : default_thetas()) {
        BoltzmannSolution sol;
        ASSERT_TRUE(solve_boltzmann(mdp, th, 10.0, Backup::kOptimal, false, sol));
        Expected<ValueFunction> ref = optimal_policy(mdp, th);
        ASSERT_TRUE(ref.has_value()) << ref.error();
        EXPECT_LT((ref->V - sol.v).lpNorm<Eigen::Infinity>(), 1e-9);
        for (int s = 0; s < mdp.num_states; ++s)
            if (sol.greedy[s] >= 0) {
                EXPECT_EQ(mdp.row_action[sol.greedy[s]], ref->policy[s]) << s;
            }
    }
}

TEST(Boltzmann, WarmStartGivesTheSameSolution) {
    const TabularMdp mdp = onion();
    const Eigen::VectorXd a = random_theta(mdp.num_features, 7, 0.5);
    const Eigen::VectorXd b = a + random_theta(mdp.num_features, 8, 0.05);
    for (Backup backup : {Backup::kSoft, Backup::kOptimal}) {
        BoltzmannSolution cold, warm;
        ASSERT_TRUE(solve_boltzmann(mdp, a, 10.0, backup, false, warm));
        ASSERT_TRUE(solve_boltzmann(mdp, b, 10.0, backup, true, warm));
        ASSERT_TRUE(solve_boltzmann(mdp, b, 10.0, backup, true, cold));
        EXPECT_LT((warm.q - cold.q).lpNorm<Eigen::Infinity>(), 1e-9);
        EXPECT_LT((warm.dq - cold.dq).lpNorm<Eigen::Infinity>(), 1e-7);
    }
}

// Central differences of q and log_pi against the analytic derivatives.
void check_gradient(const TabularMdp &mdp, const Eigen::VectorXd &th, double beta, Backup backup) {
    BoltzmannSolution sol;
    ASSERT_TRUE(solve_boltzmann(mdp, th, beta, backup, true, sol));
    const double h = 1e-6;
    for (int k = 0; k < mdp.num_features; ++k) {
        Eigen::VectorXd tp = th, tm = th;
        tp[k] += h;
        tm[k] -= h;
        BoltzmannSolution sp, sm;
        ASSERT_TRUE(solve_boltzmann(mdp, tp, beta, backup, false, sp));
        ASSERT_TRUE(solve_boltzmann(mdp, tm, beta, backup, false, sm));
        if (backup == Backup::kOptimal) {
            ASSERT_EQ(sp.greedy, sm.greedy) << "theta sits on a policy switch";
        }
        const Eigen::VectorXd dq = (sp.q - sm.q) / (2 * h);
        const Eigen::VectorXd dl = (sp.log_pi - sm.log_pi) / (2 * h);
        const double scale_q = std::max(1.0, sol.dq.col(k).lpNorm<Eigen::Infinity>());
        const double scale_l = std::max(1.0, sol.dlog_pi.col(k).lpNorm<Eigen::Infinity>());
        EXPECT_LT((dq - sol.dq.col(k)).lpNorm<Eigen::Infinity>() / scale_q, 1e-5) << "feature " << k;
        EXPECT_LT((dl - sol.dlog_pi.col(k)).lpNorm<Eigen::Infinity>() / scale_l, 1e-5) << "feature " << k;
    }
}

TEST(Boltzmann, SoftGradientMatchesFiniteDifferences) {
    const TabularMdp mdp = onion();
    check_gradient(mdp, random_theta(mdp.num_features, 11, 0.5), 10.0, Backup::kSoft);
    check_gradient(mdp, default_thetas()[1], 2.0, Backup::kSoft);
}

TEST(Boltzmann, OptimalGradientMatchesFiniteDifferencesAwayFromSwitches) {
    const TabularMdp mdp = onion();
    for (const Eigen::VectorXd &th : default_thetas()) check_gradient(mdp, th, 10.0, Backup::kOptimal);
    check_gradient(tiny_mdp(), Eigen::Vector2d(0.3, -0.1), 10.0, Backup::kOptimal);
}

TEST(Boltzmann, RejectsBadInput) {
    const TabularMdp mdp = onion();
    BoltzmannSolution sol;
    const Eigen::VectorXd th = Eigen::VectorXd::Zero(mdp.num_features);
    EXPECT_EQ(solve_boltzmann(mdp, th, 0.0, Backup::kSoft, false, sol).code(), ErrorCode::kInvalidArgument);
    EXPECT_EQ(solve_boltzmann(mdp, th, NAN, Backup::kSoft, false, sol).code(), ErrorCode::kInvalidArgument);
    EXPECT_EQ(solve_boltzmann(mdp, Eigen::VectorXd::Zero(3), 1.0, Backup::kSoft, false, sol).code(),
              ErrorCode::kInvalidArgument);
    Eigen::VectorXd bad = th;
    bad[2] = INFINITY;
    EXPECT_EQ(solve_boltzmann(mdp, bad, 1.0, Backup::kOptimal, false, sol).code(), ErrorCode::kInvalidArgument);
    // Discount 1 is the finite-horizon model (finite_horizon_test.cpp); only
    // without a horizon is it refused.
    TabularMdp undiscounted = mdp;
    undiscounted.discount = 1.0;
    undiscounted.horizon = 0;
    EXPECT_EQ(solve_boltzmann(undiscounted, th, 1.0, Backup::kSoft, false, sol).code(),
              ErrorCode::kInvalidArgument);
}

TEST(Boltzmann, RowCountsCountEveryStepAndRejectInvalidDemonstrations) {
    const TabularMdp mdp = tiny_mdp();
    Trajectory y;
    y.states = {0, 1, 1, 2};
    y.actions = {1, 0, 1};
    Expected<Eigen::MatrixXd> c = row_counts(mdp, {y});
    ASSERT_TRUE(c.has_value()) << c.error();
    EXPECT_DOUBLE_EQ(c->sum(), 3.0);
    EXPECT_DOUBLE_EQ((*c)(0, mdp.row_of(0, 1)), 1.0);
    EXPECT_DOUBLE_EQ((*c)(0, mdp.row_of(1, 0)), 1.0);
    EXPECT_DOUBLE_EQ((*c)(0, mdp.row_of(1, 1)), 1.0);
    Trajectory impossible = y;
    impossible.states[1] = 2; // action 1 from 0 cannot reach 2
    EXPECT_FALSE(row_counts(mdp, {impossible}).has_value());
    EXPECT_FALSE(row_counts(mdp, {}).has_value());
}

TEST(BaselinesRandom, IsDeterministicAndHasTheRightMoments) {
    Random a(42), b(42), c(43);
    double sum = 0, sq = 0;
    bool differs = false;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const double x = a.normal();
        EXPECT_EQ(x, b.normal());
        differs = differs || x != c.normal();
        sum += x;
        sq += x * x;
    }
    EXPECT_TRUE(differs);
    EXPECT_NEAR(sum / n, 0.0, 0.01);
    EXPECT_NEAR(sq / n, 1.0, 0.015);
}

} // namespace
} // namespace memtirl::learner::baselines
