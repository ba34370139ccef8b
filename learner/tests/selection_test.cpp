// ME-MTIRL's choice of the number of behaviours (docs/memtirl.md, section 10):
// noisy experts are not over-segmented, one behaviour is never split, two
// behaviours that differ on a single reachable state are told apart, and the
// noise-aware likelihood's gradient is exact.
#include <gtest/gtest.h>

#include <cmath>

#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "test_util.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"
}

using namespace memtirl::learner;
using namespace memtirl::learner::testing;

namespace {

// n demonstrations, behaviour i % B for the i-th, each step with probability
// eps a uniformly random admissible action instead of the policy's.
std::vector<Trajectory> noisy_demos(const TabularMdp &m, const std::vector<Policy> &pols, int n, int steps,
                                    double eps, uint64_t seed)
{
    om_rng_t rng;
    om_rng_seed(&rng, seed);
    const int *outer = m.P.outerIndexPtr(), *inner = m.P.innerIndexPtr();
    const double *prob = m.P.valuePtr();
    std::vector<Trajectory> out;
    for (int i = 0; i < n; ++i) {
        Trajectory t;
        t.id = i;
        t.label = i % static_cast<int>(pols.size());
        int s = om_rng_categorical(&rng, m.start.data(), m.num_states);
        t.states.push_back(s);
        for (int k = 0; k < steps; ++k) {
            const int r0 = m.state_row_begin[s], r1 = m.state_row_begin[s + 1];
            int r = om_rng_uniform(&rng) < eps ? r0 + static_cast<int>(om_rng_below(&rng, r1 - r0))
                                               : m.row_of(s, pols[t.label][s]);
            int j = outer[r] + om_rng_categorical(&rng, prob + outer[r], outer[r + 1] - outer[r]);
            t.actions.push_back(m.row_action[r]);
            s = inner[j];
            t.states.push_back(s);
        }
        out.push_back(std::move(t));
    }
    return out;
}

TabularMdp onion()
{
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    return m ? *m : TabularMdp{};
}

// A fork: in state 0 go left (to 1) or right (to 2); in 1 and 2 go back to 0
// or stay. Every move succeeds with 0.9 and stays put with 0.1. Features:
// 0 arrived left, 1 arrived right, 2 stayed in 1 or 2. Demonstrations start
// in 0.
TabularMdp fork_mdp()
{
    struct Out {
        int s, a, next;
        double p, f0, f1, f2;
    };
    const std::vector<Out> outs = {
        {0, 0, 0, 0.1, 0, 0, 0}, {0, 0, 1, 0.9, 1, 0, 0}, {0, 1, 0, 0.1, 0, 0, 0}, {0, 1, 2, 0.9, 0, 1, 0},
        {1, 0, 0, 0.9, 0, 0, 0}, {1, 0, 1, 0.1, 0, 0, 0}, {1, 1, 1, 1.0, 0, 0, 1},
        {2, 0, 0, 0.9, 0, 0, 0}, {2, 0, 2, 0.1, 0, 0, 0}, {2, 1, 2, 1.0, 0, 0, 1},
    };
    std::vector<mdp_file_row_t> rows;
    std::vector<int32_t> next;
    std::vector<double> prob, phi;
    for (size_t o = 0; o < outs.size(); ++o) {
        if (rows.empty() || rows.back().state != outs[o].s || rows.back().action != outs[o].a)
            rows.push_back({outs[o].s, outs[o].a, (int32_t)o, 0});
        rows.back().num_outcomes++;
        next.push_back(outs[o].next);
        prob.push_back(outs[o].p);
        phi.insert(phi.end(), {outs[o].f0, outs[o].f1, outs[o].f2});
    }
    double start[3] = {1.0, 0.0, 0.0};
    mdp_file_t f{};
    f.num_states = 3;
    f.num_actions = 2;
    f.num_features = 3;
    f.discount = 0.9;
    f.horizon = 20;
    f.start = start;
    f.num_rows = (int32_t)rows.size();
    f.rows = rows.data();
    f.num_outcomes = (int32_t)next.size();
    f.outcome_next = next.data();
    f.outcome_prob = prob.data();
    f.outcome_phi = phi.data();
    Expected<TabularMdp> m = mdp_from_file(f);
    return m ? *m : TabularMdp{};
}

Policy policy_of(const TabularMdp &m, std::initializer_list<double> w)
{
    Eigen::VectorXd th(static_cast<int>(w.size()));
    int k = 0;
    for (double x : w)
        th(k++) = x;
    return optimal_policy(m, th)->policy;
}

} // namespace

TEST(MemtirlSelection, NoisyExpertsAreNotOverSegmented)
{
    // The lambda rule (selection 0) finds 3-4 clusters on this data.
    TabularMdp m = onion();
    std::vector<Trajectory> demos = noisy_demos(m, expert_policies(m, ""), 16, 50, 0.2, 21);
    MemtirlOptions o;
    o.seed = 3;
    Expected<MultiTaskResult> r = memtirl_learn(m, demos, o);
    ASSERT_TRUE(r) << r.error();
    EXPECT_EQ(r->behaviours.size(), 2u);
    EXPECT_GE(*adjusted_rand_index(labels_of(demos), r->assignment), 0.75);
}

TEST(MemtirlSelection, OneNoisyBehaviourIsNeverSplit)
{
    TabularMdp m = onion();
    std::vector<Policy> experts = expert_policies(m, "");
    for (size_t b = 0; b < experts.size(); ++b) {
        std::vector<Trajectory> demos = noisy_demos(m, {experts[b]}, 12, 50, 0.2, 40 + b);
        Expected<MultiTaskResult> r = memtirl_learn(m, demos, MemtirlOptions{});
        ASSERT_TRUE(r) << r.error();
        EXPECT_EQ(r->behaviours.size(), 1u) << "behaviour " << b;
    }
    TabularMdp f = fork_mdp();
    std::vector<Trajectory> demos = noisy_demos(f, {policy_of(f, {1, 0, -1})}, 24, 20, 0.2, 5);
    Expected<MultiTaskResult> r = memtirl_learn(f, demos, MemtirlOptions{});
    ASSERT_TRUE(r) << r.error();
    EXPECT_EQ(r->behaviours.size(), 1u);
}

TEST(MemtirlSelection, BehavioursDifferingOnOneReachableStateAreToldApart)
{
    TabularMdp f = fork_mdp();
    Policy left = policy_of(f, {1, 0, -1}), right = policy_of(f, {0, 1, -1});
    // The two behaviours agree everywhere except in the fork.
    ASSERT_NE(left[0], right[0]);
    ASSERT_EQ(left[1], right[1]);
    ASSERT_EQ(left[2], right[2]);
    for (double eps : {0.0, 0.1}) {
        std::vector<Trajectory> demos = noisy_demos(f, {left, right}, 8, 20, eps, 9);
        Expected<MultiTaskResult> r = memtirl_learn(f, demos, MemtirlOptions{});
        ASSERT_TRUE(r) << r.error();
        EXPECT_EQ(r->behaviours.size(), 2u) << "eps " << eps;
        EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), r->assignment), 1.0) << "eps " << eps;
    }
}

TEST(MemtirlSelection, NoiseAwareGradientsMatchCentralDifferences)
{
    TabularMdp m = onion();
    std::vector<Trajectory> demos = noisy_demos(m, expert_policies(m, ""), 5, 15, 0.3, 2);
    demos[1].states.resize(10); // different lengths
    demos[1].actions.resize(9);
    const int K = OM_NUM_FEATURES, D = 2, N = 5;
    Eigen::MatrixXd x(K + 1, D);
    for (int d = 0; d < D; ++d)
        for (int k = 0; k < K; ++k)
            x(k, d) = 0.3 * std::sin(1.0 + k + 3.0 * d);
    x(K, 0) = -1.0;
    x(K, 1) = -2.5;
    Eigen::MatrixXd v(D, N);
    for (int i = 0; i < N; ++i) {
        v(0, i) = 0.2 + 0.15 * i;
        v(1, i) = 1.0 - v(0, i);
    }
    MemtirlOptions o; // evidence selection with the noise-aware likelihood
    ASSERT_EQ(o.selection, MemtirlSelection::kEvidence);
    Eigen::MatrixXd gx, gv;
    ASSERT_TRUE(memtirl_objective(m, demos, x, v, o, &gx, &gv));
    ASSERT_EQ(gx.rows(), K + 1);
    auto J = [&](const Eigen::MatrixXd &t, const Eigen::MatrixXd &vv) {
        return *memtirl_objective(m, demos, t, vv, o, nullptr, nullptr);
    };
    const double h = 1e-5;
    for (int d = 0; d < D; ++d)
        for (int k = 0; k <= K; ++k) {
            Eigen::MatrixXd p = x, q = x;
            p(k, d) += h;
            q(k, d) -= h;
            double fd = (J(p, v) - J(q, v)) / (2 * h);
            EXPECT_NEAR(gx(k, d), fd, 1e-7 * std::max(1.0, std::fabs(fd))) << d << "," << k;
        }
    for (int i = 0; i < N; ++i) {
        Eigen::MatrixXd p = v, q = v;
        p(1, i) += h;
        p(0, i) -= h;
        q(1, i) -= h;
        q(0, i) += h;
        double fd = (J(x, p) - J(x, q)) / (2 * h);
        EXPECT_NEAR(gv(1, i) - gv(0, i), fd, 1e-7 * std::max(1.0, std::fabs(fd))) << i;
    }
    // With K rows the noise logit sits at its prior mean.
    Eigen::MatrixXd xk = x.topRows(K), x2 = x;
    x2.row(K).setConstant(o.noise_prior_mean);
    EXPECT_DOUBLE_EQ(J(xk, v), J(x2, v));
}

TEST(MemtirlSelection, TheLambdaRuleStaysReachable)
{
    MethodOptions mo;
    Expected<MemtirlOptions> d = memtirl_options_from(mo);
    ASSERT_TRUE(d) << d.error();
    EXPECT_EQ(d->selection, MemtirlSelection::kEvidence);
    EXPECT_TRUE(d->noise);
    mo.params["selection"] = 0;
    Expected<MemtirlOptions> l = memtirl_options_from(mo);
    ASSERT_TRUE(l) << l.error();
    EXPECT_EQ(l->selection, MemtirlSelection::kLambda);
    mo.params["selection"] = 2;
    Expected<MemtirlOptions> bad = memtirl_options_from(mo);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("selection"), std::string::npos) << bad.error();
    mo.params = {{"likelihood", 1.0}, {"noise", 1.0}};
    bad = memtirl_options_from(mo);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("causal"), std::string::npos) << bad.error();
    mo.params = {{"likelihood", 1.0}};
    Expected<MemtirlOptions> traj = memtirl_options_from(mo);
    ASSERT_TRUE(traj) << traj.error();
    EXPECT_FALSE(traj->noise);
}

TEST(MemtirlSelection, IntegratingAssignmentsOutNeverLowersTheScore)
{
    // Short noisy demonstrations of two fork behaviours: every demonstration
    // has a finite likelihood under both clusters, so the mixture likelihood
    // (marginal=1) exceeds the classification likelihood (marginal=0) of the
    // same partition (Gibbs' inequality, strict here); with one cluster there
    // is no assignment to integrate and the two scores coincide.
    TabularMdp f = fork_mdp();
    std::vector<Trajectory> demos =
        noisy_demos(f, {policy_of(f, {1, 0, -1}), policy_of(f, {0, 1, -1})}, 10, 3, 0.3, 17);
    MemtirlOptions cls, mix;
    cls.marginal = false;
    ASSERT_TRUE(mix.marginal); // the default
    Expected<double> c2 = memtirl_partition_score(f, demos, labels_of(demos), cls);
    Expected<double> m2 = memtirl_partition_score(f, demos, labels_of(demos), mix);
    ASSERT_TRUE(c2) << c2.error();
    ASSERT_TRUE(m2) << m2.error();
    EXPECT_GT(*m2, *c2 + 1e-6);
    std::vector<int> one(demos.size(), 0);
    Expected<double> c1 = memtirl_partition_score(f, demos, one, cls);
    Expected<double> m1 = memtirl_partition_score(f, demos, one, mix);
    ASSERT_TRUE(c1 && m1);
    EXPECT_NEAR(*m1, *c1, 1e-12);
    // Bad partitions are refused with a message.
    std::vector<int> gap(demos.size(), 0);
    gap[0] = 2; // cluster 1 empty
    Expected<double> bad = memtirl_partition_score(f, demos, gap, mix);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("cluster"), std::string::npos) << bad.error();
    EXPECT_FALSE(memtirl_partition_score(f, demos, std::vector<int>(3, 0), mix));
}

TEST(MemtirlSelection, PartitionScoreIsTheScoreTheLearnerCompares)
{
    // Where the learner finds the true partition, scoring that partition
    // directly gives the score it reported (up to the v tolerance).
    TabularMdp f = fork_mdp();
    std::vector<Trajectory> demos =
        noisy_demos(f, {policy_of(f, {1, 0, -1}), policy_of(f, {0, 1, -1})}, 8, 20, 0.1, 9);
    Expected<MultiTaskResult> r = memtirl_learn(f, demos, MemtirlOptions{});
    ASSERT_TRUE(r) << r.error();
    ASSERT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), r->assignment), 1.0);
    Expected<double> s = memtirl_partition_score(f, demos, r->assignment, MemtirlOptions{});
    ASSERT_TRUE(s) << s.error();
    EXPECT_NEAR(*s, r->objective, 1e-4 * std::max(1.0, std::fabs(r->objective)));
    MethodOptions mo;
    mo.params["marginal"] = 0;
    Expected<MemtirlOptions> o = memtirl_options_from(mo);
    ASSERT_TRUE(o) << o.error();
    EXPECT_FALSE(o->marginal);
    mo.params["marginal"] = 0.5;
    Expected<MemtirlOptions> bad = memtirl_options_from(mo);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("marginal"), std::string::npos) << bad.error();
}
