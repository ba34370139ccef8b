// Discount 1 with a finite horizon in the baselines' Boltzmann solver: the
// time-expanded layout of row_counts and solve_boltzmann, checked against
// the independent finite-horizon code of the learner (causal MaxEnt's soft
// recursion, backward induction) and by central differences; then both
// baselines learn on such an MDP.
#include <cmath>

#include <gtest/gtest.h>

#include "memtirl/learner/baselines/boltzmann.hpp"
#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/experts.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/solvers.hpp"
#include "test_support.hpp"

namespace memtirl::learner::baselines {
namespace {

using testing::default_thetas;
using testing::labels_of;
using testing::sample_demos;

TabularMdp undiscounted_onion(int horizon) {
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    EXPECT_TRUE(m.has_value()) << m.error();
    m->discount = 1.0;
    m->horizon = horizon;
    return *m;
}

// Demonstrations of two lengths, so that steps-to-go differ from the horizon.
std::vector<Trajectory> mixed_lengths(const TabularMdp &mdp, int horizon) {
    std::vector<Trajectory> demos = sample_demos(mdp, 2, horizon, 4);
    std::vector<Trajectory> shorter = sample_demos(mdp, 1, horizon - 3, 9);
    demos.insert(demos.end(), shorter.begin(), shorter.end());
    return demos;
}

TEST(BoltzmannFiniteHorizon, SoftAtUnitTemperatureIsTheCausalMaxEntLikelihood) {
    const int H = 12;
    const TabularMdp mdp = undiscounted_onion(H);
    const std::vector<Trajectory> demos = mixed_lengths(mdp, H);
    for (const Eigen::VectorXd &th : default_thetas()) {
        CausalMaxEnt cm(mdp, 1.0);
        ASSERT_TRUE(cm.prepare(demos));
        ASSERT_TRUE(cm.backward(th));
        Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
        ASSERT_TRUE(counts.has_value()) << counts.error();
        EXPECT_EQ(counts->cols(), H * mdp.num_rows());
        BoltzmannSolution sol;
        ASSERT_TRUE(solve_boltzmann(mdp, th, 1.0, Backup::kSoft, false, sol));
        const Eigen::VectorXd ours = demo_log_likelihoods(*counts, sol);
        const Eigen::VectorXd causal = cm.log_likelihoods();
        ASSERT_EQ(ours.size(), causal.size());
        for (int i = 0; i < ours.size(); ++i) EXPECT_NEAR(ours[i], causal[i], 1e-9 * (1 + std::abs(causal[i])));
    }
}

TEST(BoltzmannFiniteHorizon, HardBackupValueIsTheBackwardInductionOptimum) {
    const int H = 15;
    const TabularMdp mdp = undiscounted_onion(H);
    for (const Eigen::VectorXd &th : default_thetas()) {
        BoltzmannSolution sol;
        ASSERT_TRUE(solve_boltzmann(mdp, th, 10.0, Backup::kOptimal, false, sol));
        Expected<FiniteHorizonSolution> fh = finite_horizon_optimal(mdp, th, H);
        ASSERT_TRUE(fh.has_value()) << fh.error();
        EXPECT_LT((sol.v - fh->V.col(H)).lpNorm<Eigen::Infinity>(), 1e-9);
        // Q with k steps to go is block k - 1 of the time-expanded q.
        for (int k = 1; k <= H; ++k)
            EXPECT_LT((sol.q.segment((k - 1) * mdp.num_rows(), mdp.num_rows()) - fh->Q.col(k - 1))
                          .lpNorm<Eigen::Infinity>(),
                      1e-9)
                << "k = " << k;
    }
}

void check_gradient(const TabularMdp &mdp, const Eigen::VectorXd &th, double beta, Backup backup) {
    BoltzmannSolution sol;
    ASSERT_TRUE(solve_boltzmann(mdp, th, beta, backup, true, sol));
    ASSERT_EQ(sol.dlog_pi.rows(), mdp.horizon * mdp.num_rows());
    const double h = 1e-6;
    for (int k = 0; k < mdp.num_features; ++k) {
        Eigen::VectorXd tp = th, tm = th;
        tp[k] += h;
        tm[k] -= h;
        BoltzmannSolution sp, sm;
        ASSERT_TRUE(solve_boltzmann(mdp, tp, beta, backup, false, sp));
        ASSERT_TRUE(solve_boltzmann(mdp, tm, beta, backup, false, sm));
        const Eigen::VectorXd dq = (sp.q - sm.q) / (2 * h);
        const Eigen::VectorXd dl = (sp.log_pi - sm.log_pi) / (2 * h);
        const double scale = std::max(1.0, sol.dq.col(k).lpNorm<Eigen::Infinity>());
        EXPECT_LT((dq - sol.dq.col(k)).lpNorm<Eigen::Infinity>() / scale, 1e-5) << "feature " << k;
        EXPECT_LT((dl - sol.dlog_pi.col(k)).lpNorm<Eigen::Infinity>() / scale, 1e-5) << "feature " << k;
    }
}

TEST(BoltzmannFiniteHorizon, GradientsMatchCentralDifferences) {
    const TabularMdp mdp = undiscounted_onion(8);
    {
        SCOPED_TRACE("soft, beta 3");
        check_gradient(mdp, default_thetas()[0], 3.0, Backup::kSoft);
    }
    {
        SCOPED_TRACE("soft, beta 10");
        check_gradient(mdp, default_thetas()[1], 10.0, Backup::kSoft);
    }
    // The hard max is differentiable only away from ties; the published
    // weights tie many actions in states where nothing is at stake, so a
    // generic theta is used.
    Random rng(8);
    Eigen::VectorXd th(mdp.num_features);
    for (int k = 0; k < th.size(); ++k) th[k] = rng.uniform() - 0.5;
    SCOPED_TRACE("optimal, beta 10");
    check_gradient(mdp, th, 10.0, Backup::kOptimal);
}

TEST(BoltzmannFiniteHorizon, RefusesWhatHasNoFiniteHorizonMeaning) {
    TabularMdp mdp = undiscounted_onion(5);
    BoltzmannSolution sol;
    const Eigen::VectorXd th = default_thetas()[0];
    // A demonstration longer than the horizon has no steps-to-go layout.
    EXPECT_FALSE(row_counts(mdp, sample_demos(mdp, 1, 6, 1)).has_value());
    mdp.horizon = 0;
    EXPECT_EQ(solve_boltzmann(mdp, th, 1.0, Backup::kSoft, false, sol).code(), ErrorCode::kInvalidArgument);
    mdp.horizon = 5;
    mdp.discount = 1.5;
    EXPECT_EQ(solve_boltzmann(mdp, th, 1.0, Backup::kSoft, false, sol).code(), ErrorCode::kInvalidArgument);
}

TEST(BoltzmannFiniteHorizon, BothBaselinesLearnTheTwoBehavioursWithDiscountOne) {
    const int H = 30;
    const TabularMdp mdp = undiscounted_onion(H);
    // The finite-horizon experts: time-varying optimal policies.
    std::vector<ExpertPolicy> experts;
    for (const Eigen::VectorXd &th : default_thetas()) {
        Expected<ExpertPolicy> e = make_expert_policy(mdp, th, ExpertModel{});
        ASSERT_TRUE(e.has_value()) << e.error();
        ASSERT_EQ(e->columns(), H);
        experts.push_back(*e);
    }
    Expected<std::vector<Trajectory>> sampled = sample_expert_demonstrations(mdp, experts, 16, H, 21);
    ASSERT_TRUE(sampled.has_value()) << sampled.error();
    const std::vector<Trajectory> &demos = *sampled;
    std::vector<Trajectory> unlabeled = demos;
    for (Trajectory &y : unlabeled) y.label = -1;
    for (const char *name : {"emmlirl", "dpmbirl"}) {
        std::unique_ptr<Method> m = make_method(name);
        ASSERT_TRUE(m);
        MethodOptions mo;
        mo.seed = 3;
        Expected<MultiTaskResult> r = m->learn(mdp, unlabeled, mo, {});
        ASSERT_TRUE(r.has_value()) << name << ": " << r.error();
        Expected<double> ari = adjusted_rand_index(labels_of(demos), r->assignment);
        ASSERT_TRUE(ari.has_value());
        EXPECT_DOUBLE_EQ(*ari, 1.0) << name << ": " << r->behaviours.size() << " clusters";
        std::vector<Eigen::VectorXd> learned;
        for (const LearnedBehaviour &b : r->behaviours) learned.push_back(b.theta);
        Expected<Ile> ile = mean_inverse_learning_error(mdp, default_thetas(), labels_of(demos), learned,
                                                        r->assignment);
        ASSERT_TRUE(ile.has_value()) << ile.error();
        EXPECT_LT(ile->ile_pct, 5.0) << name << " ILE " << ile->ile;
    }
}

} // namespace
} // namespace memtirl::learner::baselines
