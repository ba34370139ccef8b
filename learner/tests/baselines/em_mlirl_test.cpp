#include <cmath>

#include <gtest/gtest.h>

#include "memtirl/learner/baselines/em_mlirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "test_support.hpp"

namespace memtirl::learner::baselines {
namespace {

using testing::default_thetas;
using testing::labels_of;
using testing::sample_demos;

TabularMdp onion() {
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    EXPECT_TRUE(m.has_value()) << m.error();
    return *m;
}

TEST(EmMlirl, WeightedLogLikelihoodGradientMatchesCentralDifferences) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 3, 50, 9);
    Eigen::VectorXd w(static_cast<int>(demos.size()));
    for (int i = 0; i < w.size(); ++i) w[i] = 0.1 + 0.15 * i;
    Eigen::VectorXd th(mdp.num_features);
    th << 0.2, -0.1, 0.05, 0.3, -0.2, 0.1, 0.15, -0.05;
    for (double beta : {1.0, 10.0}) {
        Eigen::VectorXd grad;
        Expected<double> f = em_mlirl_weighted_log_likelihood(mdp, demos, w, th, beta, &grad);
        ASSERT_TRUE(f.has_value()) << f.error();
        const double h = 1e-6;
        for (int k = 0; k < mdp.num_features; ++k) {
            Eigen::VectorXd tp = th, tm = th;
            tp[k] += h;
            tm[k] -= h;
            const double fp = *em_mlirl_weighted_log_likelihood(mdp, demos, w, tp, beta, nullptr);
            const double fm = *em_mlirl_weighted_log_likelihood(mdp, demos, w, tm, beta, nullptr);
            const double fd = (fp - fm) / (2 * h);
            EXPECT_NEAR(fd, grad[k], 1e-5 * std::max(1.0, std::abs(grad[k]))) << "beta " << beta << " k " << k;
        }
    }
}

TEST(EmMlirl, ResponsibilitiesAreNormalisedAndFavourTheTrueReward) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 4, 50, 2);
    const std::vector<Eigen::VectorXd> th = default_thetas();
    Eigen::MatrixXd theta(mdp.num_features, 2);
    theta.col(0) = th[0] * 10; // a larger scale makes the Boltzmann policy near-deterministic
    theta.col(1) = th[1] * 10;
    Eigen::MatrixXd z;
    Expected<double> ll = em_mlirl_log_likelihood(mdp, demos, theta, Eigen::Vector2d(0.5, 0.5), 10.0, &z);
    ASSERT_TRUE(ll.has_value()) << ll.error();
    for (int i = 0; i < z.rows(); ++i) {
        EXPECT_NEAR(z.row(i).sum(), 1.0, 1e-12);
        EXPECT_GT(z(i, demos[static_cast<size_t>(i)].label), 0.99) << "demo " << i;
    }
}

TEST(EmMlirl, RecoversTheTwoDefaultBehavioursFromManyDemonstrations) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 32, 50, 17);
    EmMlirlOptions o;
    o.seed = 5;
    Expected<MultiTaskResult> r = em_mlirl_learn(mdp, demos, o);
    ASSERT_TRUE(r.has_value()) << r.error();
    ASSERT_EQ(r->behaviours.size(), 2u);
    Expected<double> ari = adjusted_rand_index(labels_of(demos), r->assignment);
    ASSERT_TRUE(ari.has_value());
    EXPECT_DOUBLE_EQ(*ari, 1.0);
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &b : r->behaviours) learned.push_back(b.theta);
    Expected<Ile> ile = mean_inverse_learning_error(mdp, default_thetas(), labels_of(demos), learned,
                                                    r->assignment);
    ASSERT_TRUE(ile.has_value()) << ile.error();
    EXPECT_LT(ile->ile_pct, 1.0) << "ILE " << ile->ile;
    EXPECT_NEAR(r->behaviours[0].mixture_weight + r->behaviours[1].mixture_weight, 1.0, 1e-12);
}

TEST(EmMlirl, FixedSeedGivesIdenticalResults) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 4, 50, 3);
    EmMlirlOptions o;
    o.seed = 11;
    o.restarts = 2;
    o.em_iterations = 5;
    Expected<MultiTaskResult> a = em_mlirl_learn(mdp, demos, o);
    Expected<MultiTaskResult> b = em_mlirl_learn(mdp, demos, o);
    ASSERT_TRUE(a.has_value() && b.has_value());
    ASSERT_EQ(a->behaviours.size(), b->behaviours.size());
    EXPECT_EQ(a->assignment, b->assignment);
    EXPECT_EQ(a->objective, b->objective);
    for (size_t d = 0; d < a->behaviours.size(); ++d)
        EXPECT_EQ(a->behaviours[d].theta, b->behaviours[d].theta);
    o.seed = 12;
    Expected<MultiTaskResult> c = em_mlirl_learn(mdp, demos, o);
    ASSERT_TRUE(c.has_value());
    EXPECT_NE(a->behaviours[0].theta, c->behaviours[0].theta);
}

TEST(EmMlirl, ReportsProgressAndStopsWhenCancelled) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 2, 20, 3);
    int calls = 0;
    Expected<MultiTaskResult> r = em_mlirl_learn(mdp, demos, {}, [&](const Progress &p) {
        ++calls;
        EXPECT_GE(p.progress, 0.0);
        EXPECT_LE(p.progress, 1.0);
        return calls < 3;
    });
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.status().code(), ErrorCode::kCancelled);
    EXPECT_EQ(calls, 3);
}

// A cancel is heard inside an EM iteration (at the M-step's solves), not only
// after it: on a large MDP one iteration can take minutes.
TEST(EmMlirl, CancelIsHeardBeforeTheFirstIterationEnds) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 2, 20, 3);
    int calls = 0, first_iteration = -1;
    Expected<MultiTaskResult> r = em_mlirl_learn(mdp, demos, {}, [&](const Progress &p) {
        if (calls++ == 0) first_iteration = p.iteration;
        return false;
    });
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.status().code(), ErrorCode::kCancelled);
    EXPECT_EQ(first_iteration, 0);
    EXPECT_EQ(calls, 1);
}

TEST(EmMlirl, RejectsBadInputWithClearErrors) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 1, 10, 3);
    EmMlirlOptions o;
    o.clusters = 0;
    EXPECT_EQ(em_mlirl_learn(mdp, demos, o).status().code(), ErrorCode::kInvalidArgument);
    EXPECT_EQ(em_mlirl_learn(mdp, {}, {}).status().code(), ErrorCode::kInvalidArgument);
    std::vector<Trajectory> broken = demos;
    broken[0].actions[0] = -1;
    EXPECT_EQ(em_mlirl_learn(mdp, broken, {}).status().code(), ErrorCode::kInvalidArgument);

    MethodOptions mo;
    mo.params["clusters"] = 3;
    Expected<EmMlirlOptions> ok = em_mlirl_options_from(mo);
    ASSERT_TRUE(ok.has_value()) << ok.error();
    EXPECT_EQ(ok->clusters, 3);
    mo.params["clusters"] = 7; // above max_clusters = 6
    EXPECT_FALSE(em_mlirl_options_from(mo).has_value());
    mo.params["clusters"] = 2.5;
    EXPECT_FALSE(em_mlirl_options_from(mo).has_value());
    mo.params.clear();
    mo.params["lambda"] = 1; // an ME-MTIRL key
    Expected<EmMlirlOptions> unknown = em_mlirl_options_from(mo);
    ASSERT_FALSE(unknown.has_value());
    EXPECT_NE(unknown.error().find("lambda"), std::string::npos);
    mo.params.clear();
    mo.params["beta"] = -1;
    EXPECT_FALSE(em_mlirl_options_from(mo).has_value());
}

TEST(EmMlirl, IsRegisteredAsEmmlirl) {
    std::unique_ptr<Method> m = make_method("emmlirl");
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name(), "emmlirl");
    const TabularMdp mdp = onion();
    MethodOptions mo;
    mo.max_iterations = 2;
    mo.params["restarts"] = 1;
    Expected<MultiTaskResult> r = m->learn(mdp, sample_demos(mdp, 2, 20, 4), mo, {});
    ASSERT_TRUE(r.has_value()) << r.error();
    EXPECT_EQ(r->method, "emmlirl");
    EXPECT_LE(r->iterations, 2);
    for (const LearnedBehaviour &b : r->behaviours) EXPECT_EQ(b.policy.size(), size_t(mdp.num_states));
}

} // namespace
} // namespace memtirl::learner::baselines
