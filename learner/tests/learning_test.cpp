// Gradients, MaxEnt recovery, ME-MTIRL clustering, metrics, bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "memtirl/learner/maxent.hpp"
#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/metrics.hpp"
#include "test_util.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
}

using namespace memtirl::learner;
using namespace memtirl::learner::testing;

namespace {

const std::string kThree = std::string(MEMTIRL_SOURCE_DIR) + "/learner/tests/data/three_behaviours.ini";

TabularMdp onion()
{
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    return m ? *m : TabularMdp{};
}

std::vector<Trajectory> demos_of(const TabularMdp &m, const std::string &cfg, int n, int steps,
                                 uint64_t seed, std::vector<Eigen::VectorXd> *thetas = nullptr)
{
    Expected<std::vector<Trajectory>> d =
        sample_demonstrations(m, expert_policies(m, cfg, thetas), n, steps, seed);
    return d ? *d : std::vector<Trajectory>{};
}

Eigen::VectorXd test_theta()
{
    Eigen::VectorXd th(OM_NUM_FEATURES);
    th << 0.3, -0.2, 0.1, 0.5, -0.4, 0.6, 0.2, -0.3;
    return th;
}

} // namespace

class GradientTest : public ::testing::TestWithParam<LikelihoodModel> {};

TEST_P(GradientTest, MaxEntMatchesCentralDifferences)
{
    TabularMdp m = onion();
    std::vector<Trajectory> demos = demos_of(m, "", 6, 20, 7);
    // Different lengths exercise the per-length forward passes.
    demos[0].states.resize(13);
    demos[0].actions.resize(12);
    MaxEntOptions o;
    o.likelihood = GetParam();
    o.prior_sigma = 2.0;
    Eigen::VectorXd th = test_theta(), g;
    ASSERT_TRUE(maxent_objective(m, demos, th, o, &g));
    const double h = 1e-5;
    for (int k = 0; k < th.size(); ++k) {
        Eigen::VectorXd p = th, q = th;
        p(k) += h;
        q(k) -= h;
        double fd = (*maxent_objective(m, demos, p, o, nullptr) - *maxent_objective(m, demos, q, o, nullptr)) / (2 * h);
        EXPECT_NEAR(g(k), fd, 1e-7 * std::max(1.0, std::fabs(fd))) << "feature " << k;
    }
}

TEST_P(GradientTest, MemtirlThetaAndVMatchCentralDifferences)
{
    TabularMdp m = onion();
    std::vector<Trajectory> demos = demos_of(m, "", 5, 15, 3);
    const int D = 3, N = 5;
    Eigen::MatrixXd theta(OM_NUM_FEATURES, D);
    for (int d = 0; d < D; ++d)
        theta.col(d) = test_theta() * (1.0 - 0.4 * d) + Eigen::VectorXd::Constant(OM_NUM_FEATURES, 0.05 * d);
    Eigen::MatrixXd v(D, N);
    for (int i = 0; i < N; ++i)
        for (int d = 0; d < D; ++d)
            v(d, i) = 1.0 + ((i + 2 * d) % 3);
    for (int i = 0; i < N; ++i)
        v.col(i) /= v.col(i).sum();
    MemtirlOptions o;
    o.likelihood = GetParam();
    o.lambda = 1.5;
    Eigen::MatrixXd gt, gv;
    ASSERT_TRUE(memtirl_objective(m, demos, theta, v, o, &gt, &gv));
    auto J = [&](const Eigen::MatrixXd &t, const Eigen::MatrixXd &vv) {
        return *memtirl_objective(m, demos, t, vv, o, nullptr, nullptr);
    };
    const double h = 1e-5;
    for (int d = 0; d < D; ++d)
        for (int k = 0; k < OM_NUM_FEATURES; ++k) {
            Eigen::MatrixXd p = theta, q = theta;
            p(k, d) += h;
            q(k, d) -= h;
            double fd = (J(p, v) - J(q, v)) / (2 * h);
            EXPECT_NEAR(gt(k, d), fd, 1e-7 * std::max(1.0, std::fabs(fd))) << d << "," << k;
        }
    // v lives on the simplex: check directional derivatives along e_d - e_0.
    for (int i = 0; i < N; ++i)
        for (int d = 1; d < D; ++d) {
            Eigen::MatrixXd p = v, q = v;
            p(d, i) += h;
            p(0, i) -= h;
            q(d, i) -= h;
            q(0, i) += h;
            double fd = (J(theta, p) - J(theta, q)) / (2 * h);
            EXPECT_NEAR(gv(d, i) - gv(0, i), fd, 1e-7 * std::max(1.0, std::fabs(fd))) << d << "," << i;
        }
}

INSTANTIATE_TEST_SUITE_P(Likelihoods, GradientTest,
                         ::testing::Values(LikelihoodModel::kCausal, LikelihoodModel::kTrajectory));

TEST(MaxEnt, RecoversTheExpertPolicyOnVisitedStates)
{
    TabularMdp m = onion();
    std::vector<Policy> experts = expert_policies(m, "");
    ASSERT_EQ(experts.size(), 2u);
    for (size_t b = 0; b < experts.size(); ++b) {
        Expected<std::vector<Trajectory>> demos = sample_demonstrations(m, {experts[b]}, 48, 50, 11 + b);
        ASSERT_TRUE(demos);
        Expected<MaxEntResult> r = maxent_irl(m, *demos);
        ASSERT_TRUE(r) << r.error();
        EXPECT_GT(r->iterations, 0);
        EXPECT_LT(r->gradient_norm, 1e-4);
        Expected<ValueFunction> learned = optimal_policy(m, r->theta);
        ASSERT_TRUE(learned);
        int visited = 0;
        std::vector<char> seen(m.num_states, 0);
        for (const Trajectory &t : *demos)
            for (int q = 0; q < t.steps(); ++q)
                seen[t.states[q]] = 1;
        for (int s = 0; s < m.num_states; ++s)
            if (seen[s]) {
                ++visited;
                EXPECT_EQ(learned->policy[s], experts[b][s]) << "behaviour " << b << " state " << s;
            }
        EXPECT_GE(visited, 8);
    }
}

TEST(Memtirl, FindsTheTwoDefaultBehaviours)
{
    TabularMdp m = onion();
    for (uint64_t seed : {1u, 2u}) {
        std::vector<Trajectory> demos = demos_of(m, "", 16, 50, seed);
        MemtirlOptions o;
        o.seed = seed;
        Expected<MultiTaskResult> r = memtirl_learn(m, demos, o);
        ASSERT_TRUE(r) << r.error();
        EXPECT_EQ(r->behaviours.size(), 2u);
        EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), r->assignment), 1.0);
        double mix = 0.0;
        for (const LearnedBehaviour &b : r->behaviours) {
            mix += b.mixture_weight;
            EXPECT_EQ((int)b.policy.size(), m.num_states);
        }
        EXPECT_NEAR(mix, 1.0, 1e-12);
    }
}

TEST(Memtirl, FindsThreeBehavioursInAThreeBehaviourConfig)
{
    TabularMdp m = onion();
    std::vector<Eigen::VectorXd> truth;
    std::vector<Trajectory> demos = demos_of(m, kThree, 24, 50, 5, &truth);
    ASSERT_EQ(truth.size(), 3u);
    Expected<MultiTaskResult> r = memtirl_learn(m, demos, MemtirlOptions{});
    ASSERT_TRUE(r) << r.error();
    EXPECT_EQ(r->behaviours.size(), 3u);
    EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), r->assignment), 1.0);
}

TEST(Memtirl, FixedSeedGivesIdenticalResults)
{
    TabularMdp m = onion();
    std::vector<Trajectory> demos = demos_of(m, "", 8, 30, 9);
    MemtirlOptions o;
    o.seed = 42;
    Expected<MultiTaskResult> a = memtirl_learn(m, demos, o), b = memtirl_learn(m, demos, o);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->behaviours.size(), b->behaviours.size());
    EXPECT_EQ(a->assignment, b->assignment);
    EXPECT_EQ(a->objective, b->objective);
    for (size_t d = 0; d < a->behaviours.size(); ++d)
        EXPECT_TRUE(a->behaviours[d].theta == b->behaviours[d].theta);
}

TEST(Metrics, IleOfTheTrueWeightsIsZero)
{
    TabularMdp m = onion();
    std::vector<Eigen::VectorXd> truth;
    std::vector<Trajectory> demos = demos_of(m, "", 6, 10, 1, &truth);
    Expected<Ile> e = mean_inverse_learning_error(m, truth, labels_of(demos), truth, labels_of(demos));
    ASSERT_TRUE(e) << e.error();
    EXPECT_EQ(e->ile, 0.0);
    EXPECT_EQ(e->ile_all, 0.0);
    EXPECT_EQ(e->ile_start, 0.0);
    EXPECT_GT(e->num_states, 0);
    // Swapping the two behaviours' rewards costs value.
    std::vector<Eigen::VectorXd> swapped{truth[1], truth[0]};
    Expected<Ile> bad = mean_inverse_learning_error(m, truth, labels_of(demos), swapped, labels_of(demos));
    ASSERT_TRUE(bad);
    EXPECT_GT(bad->ile, 0.0);
    EXPECT_GT(bad->ile_pct, 0.0);
    EXPECT_LE(bad->ile, bad->ile_all);
}

TEST(Metrics, AdjustedRandIndexKnownValues)
{
    EXPECT_DOUBLE_EQ(*adjusted_rand_index({0, 0, 1, 1}, {5, 5, 2, 2}), 1.0);
    EXPECT_DOUBLE_EQ(*adjusted_rand_index({0, 0, 0, 0}, {1, 1, 1, 1}), 1.0);
    // Hubert-Arabie example: labels {0,0,1,1,2,2} vs {0,0,1,2,2,2}: 0.444...
    EXPECT_NEAR(*adjusted_rand_index({0, 0, 1, 1, 2, 2}, {0, 0, 1, 2, 2, 2}), 0.4444444444444444, 1e-12);
    EXPECT_LT(*adjusted_rand_index({0, 1, 0, 1}, {0, 0, 1, 1}), 0.0);
    EXPECT_FALSE(adjusted_rand_index({0}, {0, 1}));
    EXPECT_EQ(count_clusters({3, 1, 3, 7}), 3);
}

TEST(BadInput, ClearErrors)
{
    TabularMdp m = onion();
    std::vector<Trajectory> demos = demos_of(m, "", 4, 10, 2);
    std::unique_ptr<Method> me = make_method("memtirl");
    ASSERT_TRUE(me);
    Expected<MultiTaskResult> r = me->learn(m, {}, MethodOptions{}, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("empty"), std::string::npos) << r.error();

    std::vector<Trajectory> bad = demos;
    int s = bad[1].states[3];
    int inadmissible = -1;
    for (int a = 0; a < m.num_actions; ++a)
        if (m.row_of(s, a) < 0)
            inadmissible = a;
    ASSERT_GE(inadmissible, 0);
    bad[1].actions[3] = inadmissible;
    r = me->learn(m, bad, MethodOptions{}, {});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().find("not admissible"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("step 3"), std::string::npos) << r.error();

    bad = demos;
    bad[0].states[2] = 999;
    r = make_method("maxent")->learn(m, bad, MethodOptions{}, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("out of range"), std::string::npos) << r.error();

    Eigen::VectorXd g;
    Expected<double> j = maxent_objective(m, demos, Eigen::VectorXd::Zero(3), MaxEntOptions{}, &g);
    ASSERT_FALSE(j);
    EXPECT_NE(j.error().find("3 weights"), std::string::npos) << j.error();
    Eigen::VectorXd nan = Eigen::VectorXd::Zero(OM_NUM_FEATURES);
    nan(2) = std::nan("");
    j = maxent_objective(m, demos, nan, MaxEntOptions{}, &g);
    ASSERT_FALSE(j);
    EXPECT_NE(j.error().find("NaN"), std::string::npos) << j.error();

    MethodOptions mo;
    mo.params["lambda"] = std::nan("");
    r = me->learn(m, demos, mo, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("lambda"), std::string::npos) << r.error();
    mo.params.clear();
    mo.params["no_such_option"] = 1.0;
    r = me->learn(m, demos, mo, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("unknown parameter"), std::string::npos) << r.error();

    Expected<Ile> e = inverse_learning_error(m, test_theta(), Eigen::VectorXd::Zero(2));
    ASSERT_FALSE(e);
}

TEST(Registry, KnowsTheMethodsAndCancels)
{
    std::vector<std::string> names = method_names();
    ASSERT_GE(names.size(), 2u);
    EXPECT_EQ(names[0], "maxent");
    EXPECT_EQ(names[1], "memtirl");
    EXPECT_EQ(make_method("nonsense"), nullptr);
    TabularMdp m = onion();
    std::vector<Trajectory> demos = demos_of(m, "", 8, 20, 4);
    for (const std::string &name : {std::string("maxent"), std::string("memtirl")}) {
        int calls = 0;
        Expected<MultiTaskResult> r = make_method(name)->learn(m, demos, MethodOptions{}, [&](const Progress &p) {
            EXPECT_GE(p.progress, 0.0);
            EXPECT_LE(p.progress, 1.0);
            return ++calls < 3;
        });
        ASSERT_FALSE(r) << name;
        EXPECT_EQ(r.status().code(), ErrorCode::kCancelled) << name;
        EXPECT_EQ(calls, 3) << name;
    }
    Expected<MultiTaskResult> ok = make_method("maxent")->learn(m, demos, MethodOptions{}, {});
    ASSERT_TRUE(ok) << ok.error();
    EXPECT_EQ(ok->behaviours.size(), 1u);
    EXPECT_EQ(ok->assignment, std::vector<int>(demos.size(), 0));
}
