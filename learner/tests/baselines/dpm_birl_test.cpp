#include <cmath>

#include <gtest/gtest.h>

#include "memtirl/learner/baselines/boltzmann.hpp"
#include "memtirl/learner/baselines/dpm_birl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "test_support.hpp"

namespace memtirl::learner::baselines {
namespace {

using testing::default_thetas;
using testing::labels_of;
using testing::sample_demos;
using testing::tiny_mdp;

TabularMdp onion() {
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    EXPECT_TRUE(m.has_value()) << m.error();
    return *m;
}

Trajectory traj(std::vector<int> s, std::vector<int> a) {
    Trajectory y;
    y.states = std::move(s);
    y.actions = std::move(a);
    return y;
}

std::vector<Trajectory> tiny_demos() {
    return {traj({0, 1, 2, 2, 2}, {1, 1, 0, 0}), traj({0, 0, 1, 2}, {1, 1, 1}),
            traj({2, 2, 0, 1}, {0, 1, 1})};
}

// log P(demos | theta) on the tiny MDP from an independent dense value
// iteration, so the posterior below does not reuse the code under test.
double tiny_log_likelihood(const TabularMdp &m, const std::vector<Trajectory> &demos,
                           const Eigen::Vector2d &th, double beta) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(3), q(6);
    for (int it = 0; it < 400; ++it) { // 0.9^400 < 1e-18
        for (int r = 0; r < 6; ++r) {
            double acc = m.expected_phi.row(r).dot(th);
            for (SparseRowMatrix::InnerIterator e(m.P, r); e; ++e) acc += m.discount * e.value() * v[e.col()];
            q[r] = acc;
        }
        for (int s = 0; s < 3; ++s) v[s] = std::max(q[2 * s], q[2 * s + 1]);
    }
    double ll = 0.0;
    for (const Trajectory &y : demos)
        for (int t = 0; t < y.steps(); ++t) {
            const int s = y.states[static_cast<size_t>(t)], a = y.actions[static_cast<size_t>(t)];
            const double hi = std::max(q[2 * s], q[2 * s + 1]);
            const double lse = beta * hi + std::log(std::exp(beta * (q[2 * s] - hi)) + std::exp(beta * (q[2 * s + 1] - hi)));
            ll += beta * q[2 * s + a] - lse;
        }
    return ll;
}

// Mean and standard error of a chain by batch means (the chain is autocorrelated).
void batch_means(const Eigen::VectorXd &x, int batches, double &mean, double &se) {
    const int len = static_cast<int>(x.size()) / batches;
    Eigen::VectorXd m(batches);
    for (int b = 0; b < batches; ++b) m[b] = x.segment(b * len, len).mean();
    mean = m.mean();
    se = std::sqrt((m.array() - mean).square().sum() / (batches - 1) / batches);
}

TEST(DpmBirl, SamplerTargetsTheGridPosteriorOnATinyProblem) {
    const TabularMdp mdp = tiny_mdp();
    const std::vector<Trajectory> demos = tiny_demos();
    DpmBirlOptions o;
    o.alpha = 1e-9; // one cluster: new tables are (almost surely) never proposed
    o.iterations = 22000;
    o.burn_in = 2000;
    o.keep_trace = true;
    o.seed = 21;

    // The grid posterior: truncated N(0, 0.1^2) prior times the Boltzmann likelihood.
    const int G = 201;
    const double lo = -0.6, hi = 0.6, dx = (hi - lo) / (G - 1);
    Eigen::MatrixXd logp(G, G);
    for (int i = 0; i < G; ++i)
        for (int j = 0; j < G; ++j) {
            const Eigen::Vector2d th(lo + i * dx, lo + j * dx);
            logp(i, j) = tiny_log_likelihood(mdp, demos, th, o.beta) -
                         th.squaredNorm() / (2 * o.prior_sigma * o.prior_sigma);
        }
    const Eigen::MatrixXd p = (logp.array() - logp.maxCoeff()).exp();
    const double Z = p.sum();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero(), var = Eigen::Vector2d::Zero();
    for (int i = 0; i < G; ++i)
        for (int j = 0; j < G; ++j) {
            mean[0] += p(i, j) * (lo + i * dx) / Z;
            mean[1] += p(i, j) * (lo + j * dx) / Z;
        }
    double edge = 0.0;
    for (int i = 0; i < G; ++i)
        for (int j = 0; j < G; ++j) {
            var[0] += p(i, j) * std::pow(lo + i * dx - mean[0], 2) / Z;
            var[1] += p(i, j) * std::pow(lo + j * dx - mean[1], 2) / Z;
            if (i == 0 || j == 0 || i == G - 1 || j == G - 1) edge += p(i, j) / Z;
        }
    ASSERT_LT(edge, 1e-8) << "the grid must hold the whole posterior";
    // The data must move the posterior away from the prior, or the test proves little.
    ASSERT_GT(std::abs(mean[0]), 0.02);
    ASSERT_LT(var[0], 0.8 * o.prior_sigma * o.prior_sigma);

    Expected<DpmBirlResult> r = dpm_birl_sample(mdp, demos, o);
    ASSERT_TRUE(r.has_value()) << r.error();
    const DpmBirlTrace &tr = r->trace;
    ASSERT_EQ(tr.first_theta.cols(), o.iterations - o.burn_in);
    for (int c : tr.clusters) ASSERT_EQ(c, 1);
    EXPECT_GT(tr.weight_acceptance, 0.3);
    EXPECT_LT(tr.weight_acceptance, 0.85);
    for (int k = 0; k < 2; ++k) {
        const Eigen::VectorXd x = tr.first_theta.row(k).transpose();
        double m = 0, se = 0;
        batch_means(x, 40, m, se);
        const Eigen::VectorXd sq = (x.array() - mean[k]).square();
        double v = 0, vse = 0;
        batch_means(sq, 40, v, vse);
        std::printf("theta_%d: grid mean %.5f var %.3e | sampled mean %.5f (se %.1e) var %.3e (se %.1e)\n", k,
                    mean[k], var[k], m, se, v, vse);
        EXPECT_NEAR(m, mean[k], 4 * se + 1e-4) << "feature " << k;
        EXPECT_NEAR(v, var[k], 4 * vse + 1e-6) << "feature " << k;
        EXPECT_LT(se, 0.1 * std::sqrt(var[k])) << "the chain is too short to test anything";
    }
}

// The cluster moves too: with two demonstrations the DP posterior has two
// partitions, and P(one cluster | data) follows from three integrals over
// the prior, P(same) / P(split) = [1/(1+alpha) Z_12] / [alpha/(1+alpha) Z_1 Z_2]
// with Z_S = E_prior[P(y_S | theta)], computed on the grid.
TEST(DpmBirl, SamplerTargetsThePartitionPosteriorOfTwoDemonstrations) {
    const TabularMdp mdp = tiny_mdp();
    const std::vector<Trajectory> demos = {traj({0, 1, 2, 2, 2}, {1, 1, 0, 0}),
                                           traj({1, 1, 1, 2}, {0, 0, 1})};
    DpmBirlOptions o;
    o.alpha = 1.0;
    o.iterations = 22000;
    o.burn_in = 2000;
    o.keep_trace = true;
    o.seed = 4;
    const int G = 201;
    const double lo = -0.6, hi = 0.6, dx = (hi - lo) / (G - 1);
    double norm = 0, z1 = 0, z2 = 0, z12 = 0;
    for (int i = 0; i < G; ++i)
        for (int j = 0; j < G; ++j) {
            const Eigen::Vector2d th(lo + i * dx, lo + j * dx);
            const double prior = std::exp(-th.squaredNorm() / (2 * o.prior_sigma * o.prior_sigma));
            const double l1 = std::exp(tiny_log_likelihood(mdp, {demos[0]}, th, o.beta));
            const double l2 = std::exp(tiny_log_likelihood(mdp, {demos[1]}, th, o.beta));
            norm += prior;
            z1 += prior * l1;
            z2 += prior * l2;
            z12 += prior * l1 * l2;
        }
    z1 /= norm;
    z2 /= norm;
    z12 /= norm;
    const double same = z12 / (1 + o.alpha), split = o.alpha * z1 * z2 / (1 + o.alpha);
    const double p_one = same / (same + split);
    // Both partitions must be plausible, or the test proves little.
    ASSERT_GT(p_one, 0.15);
    ASSERT_LT(p_one, 0.85);

    Expected<DpmBirlResult> r = dpm_birl_sample(mdp, demos, o);
    ASSERT_TRUE(r.has_value()) << r.error();
    Eigen::VectorXd one(static_cast<int>(r->trace.clusters.size()));
    for (int k = 0; k < one.size(); ++k) one[k] = r->trace.clusters[static_cast<size_t>(k)] == 1 ? 1.0 : 0.0;
    double m = 0, se = 0;
    batch_means(one, 40, m, se);
    std::printf("P(one cluster): integrated %.4f, sampled %.4f (se %.4f)\n", p_one, m, se);
    EXPECT_NEAR(m, p_one, 4 * se + 1e-3);
    EXPECT_LT(se, 0.03) << "the chain is too short to test anything";
}

TEST(DpmBirl, LogLikelihoodGradientMatchesCentralDifferences) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 2, 50, 4);
    for (const Eigen::VectorXd &th : default_thetas()) {
        Eigen::VectorXd g;
        ASSERT_TRUE(dpm_birl_log_likelihood(mdp, demos, th, 10.0, &g).has_value());
        const double h = 1e-7;
        for (int k = 0; k < mdp.num_features; ++k) {
            Eigen::VectorXd tp = th, tm = th;
            tp[k] += h;
            tm[k] -= h;
            const double fd = (*dpm_birl_log_likelihood(mdp, demos, tp, 10.0, nullptr) -
                               *dpm_birl_log_likelihood(mdp, demos, tm, 10.0, nullptr)) / (2 * h);
            EXPECT_NEAR(fd, g[k], 1e-4 * std::max(1.0, std::abs(g[k]))) << "feature " << k;
        }
    }
}

TEST(DpmBirl, LogPosteriorHasTheCrpAndTruncatedPriorTerms) {
    const TabularMdp mdp = tiny_mdp();
    const std::vector<Trajectory> demos = tiny_demos();
    DpmBirlOptions o;
    o.alpha = 0.7;
    Eigen::MatrixXd th(2, 2);
    th << 0.1, -0.05, 0.02, 0.2;
    const std::vector<int> c = {0, 1, 0};
    Expected<double> lp = dpm_birl_log_posterior(mdp, demos, c, th, o);
    ASSERT_TRUE(lp.has_value()) << lp.error();
    double expect = 2 * std::log(o.alpha) + std::lgamma(o.alpha) - std::lgamma(o.alpha + 3) +
                    std::lgamma(2.0) + std::lgamma(1.0);
    const double norm = std::log(o.prior_sigma * std::sqrt(2 * M_PI) * std::erf(1.0 / (o.prior_sigma * std::sqrt(2.0))));
    for (int k = 0; k < 2; ++k)
        expect += -th.col(k).squaredNorm() / (2 * o.prior_sigma * o.prior_sigma) - 2 * norm;
    for (int i = 0; i < 3; ++i)
        expect += tiny_log_likelihood(mdp, {demos[static_cast<size_t>(i)]},
                                      th.col(c[static_cast<size_t>(i)]), o.beta);
    EXPECT_NEAR(*lp, expect, 1e-8);
    Eigen::MatrixXd outside = th;
    outside(0, 0) = 1.5;
    EXPECT_EQ(*dpm_birl_log_posterior(mdp, demos, c, outside, o), -INFINITY);
    EXPECT_FALSE(dpm_birl_log_posterior(mdp, demos, {0, 0, 0}, th, o).has_value()); // empty cluster 1
}

TEST(DpmBirl, RecoversTheTwoDefaultBehavioursFromManyDemonstrations) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 32, 50, 17);
    DpmBirlOptions o;
    o.seed = 5;
    o.max_clusters = 6;
    Expected<DpmBirlResult> r = dpm_birl_sample(mdp, demos, o);
    ASSERT_TRUE(r.has_value()) << r.error();
    const MultiTaskResult &res = r->result;
    std::printf("clusters %zu, assignment acceptance %.3f, weight acceptance %.3f, step x%.3f, %.2f ms/sweep\n",
                res.behaviours.size(), r->trace.assignment_acceptance, r->trace.weight_acceptance,
                r->trace.step_multiplier, 1e3 * r->trace.seconds_per_sweep);
    EXPECT_EQ(res.behaviours.size(), 2u);
    Expected<double> ari = adjusted_rand_index(labels_of(demos), res.assignment);
    ASSERT_TRUE(ari.has_value());
    EXPECT_DOUBLE_EQ(*ari, 1.0);
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &b : res.behaviours) learned.push_back(b.theta);
    Expected<Ile> ile = mean_inverse_learning_error(mdp, default_thetas(), labels_of(demos), learned,
                                                    res.assignment);
    ASSERT_TRUE(ile.has_value()) << ile.error();
    EXPECT_LT(ile->ile_pct, 1.0) << "ILE " << ile->ile;
    for (const LearnedBehaviour &b : res.behaviours) EXPECT_LE(b.theta.lpNorm<Eigen::Infinity>(), 1.0);
}

TEST(DpmBirl, FixedSeedGivesIdenticalResults) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 4, 30, 3);
    DpmBirlOptions o;
    o.seed = 8;
    o.iterations = 20;
    o.burn_in = 5;
    o.keep_trace = true;
    Expected<DpmBirlResult> a = dpm_birl_sample(mdp, demos, o);
    Expected<DpmBirlResult> b = dpm_birl_sample(mdp, demos, o);
    ASSERT_TRUE(a.has_value() && b.has_value());
    EXPECT_EQ(a->result.assignment, b->result.assignment);
    EXPECT_EQ(a->result.objective, b->result.objective);
    EXPECT_EQ(a->trace.log_posterior, b->trace.log_posterior);
    EXPECT_EQ(a->trace.first_theta, b->trace.first_theta);
    o.seed = 9;
    Expected<DpmBirlResult> c = dpm_birl_sample(mdp, demos, o);
    ASSERT_TRUE(c.has_value());
    EXPECT_NE(a->trace.log_posterior, c->trace.log_posterior);
}

TEST(DpmBirl, RespectsTheClusterBoundAndReportsProgress) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 6, 20, 3);
    DpmBirlOptions o;
    o.alpha = 50; // many tables would open without the bound
    o.max_clusters = 2;
    o.iterations = 15;
    o.burn_in = 5;
    o.keep_trace = true;
    // Reports repeat within a sweep (so a cancel is heard there); each sweep
    // adds one new iteration.
    int sweeps = 0, seen = 0;
    Expected<DpmBirlResult> r = dpm_birl_sample(mdp, demos, o, [&](const Progress &p) {
        EXPECT_GE(p.iteration, seen);
        if (p.iteration > seen) {
            ++sweeps;
            seen = p.iteration;
        }
        EXPECT_LE(p.clusters, 2);
        return true;
    });
    ASSERT_TRUE(r.has_value()) << r.error();
    EXPECT_EQ(sweeps, o.iterations);
    for (int c : r->trace.clusters) EXPECT_LE(c, 2);
    int cancel_calls = 0;
    Expected<DpmBirlResult> cancelled = dpm_birl_sample(mdp, demos, o, [&](const Progress &) {
        return ++cancel_calls < 4;
    });
    ASSERT_FALSE(cancelled.has_value());
    EXPECT_EQ(cancelled.status().code(), ErrorCode::kCancelled);
    EXPECT_EQ(cancel_calls, 4);
}

// A cancel is heard within the first sweep, before its weight moves run.
TEST(DpmBirl, CancelIsHeardBeforeTheFirstSweepEnds) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 6, 20, 3);
    int calls = 0, first_iteration = -1;
    Expected<DpmBirlResult> r = dpm_birl_sample(mdp, demos, {}, [&](const Progress &p) {
        if (calls++ == 0) first_iteration = p.iteration;
        return false;
    });
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.status().code(), ErrorCode::kCancelled);
    EXPECT_EQ(first_iteration, 0);
    EXPECT_EQ(calls, 1);
}

TEST(DpmBirl, RejectsBadInputWithClearErrors) {
    const TabularMdp mdp = onion();
    const std::vector<Trajectory> demos = sample_demos(mdp, 1, 10, 3);
    auto code = [&](DpmBirlOptions o) { return dpm_birl_sample(mdp, demos, o).status().code(); };
    DpmBirlOptions o;
    o.alpha = 0;
    EXPECT_EQ(code(o), ErrorCode::kInvalidArgument);
    o = {};
    o.burn_in = o.iterations;
    EXPECT_EQ(code(o), ErrorCode::kInvalidArgument);
    o = {};
    o.prior_sigma = -1;
    EXPECT_EQ(code(o), ErrorCode::kInvalidArgument);
    o = {};
    o.step_size = 0;
    EXPECT_EQ(code(o), ErrorCode::kInvalidArgument);
    EXPECT_EQ(dpm_birl_sample(mdp, {}, {}).status().code(), ErrorCode::kInvalidArgument);

    MethodOptions mo;
    mo.max_iterations = 40;
    Expected<DpmBirlOptions> ok = dpm_birl_options_from(mo);
    ASSERT_TRUE(ok.has_value()) << ok.error();
    EXPECT_EQ(ok->iterations, 40);
    EXPECT_LT(ok->burn_in, 40);
    mo.params["adapt_step"] = 2;
    EXPECT_FALSE(dpm_birl_options_from(mo).has_value());
    mo.params.clear();
    mo.params["restarts"] = 2; // an EM-MLIRL key
    Expected<DpmBirlOptions> unknown = dpm_birl_options_from(mo);
    ASSERT_FALSE(unknown.has_value());
    EXPECT_NE(unknown.error().find("restarts"), std::string::npos);
}

TEST(DpmBirl, IsRegisteredAsDpmbirl) {
    std::unique_ptr<Method> m = make_method("dpmbirl");
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name(), "dpmbirl");
    const TabularMdp mdp = onion();
    MethodOptions mo;
    mo.max_iterations = 6;
    Expected<MultiTaskResult> r = m->learn(mdp, sample_demos(mdp, 2, 20, 4), mo, {});
    ASSERT_TRUE(r.has_value()) << r.error();
    EXPECT_EQ(r->method, "dpmbirl");
    for (const LearnedBehaviour &b : r->behaviours) EXPECT_EQ(b.policy.size(), size_t(mdp.num_states));
}

} // namespace
} // namespace memtirl::learner::baselines
