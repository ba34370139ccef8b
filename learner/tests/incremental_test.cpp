// Incremental ME-MTIRL (memtirl_learn_warm): the same learner as a cold run
// on the same data, a behaviour that appears mid-stream is found, one that
// stops appearing keeps its cluster.
#include <gtest/gtest.h>

#include <cmath>

#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "memtirl_internal.hpp"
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

// @p n demonstrations of the behaviours @p which of three_behaviours.ini,
// labelled with their index in that file, ids from @p first_id.
std::vector<Trajectory> stream(const TabularMdp &m, const std::vector<int> &which, int n, uint64_t seed,
                               int64_t first_id)
{
    std::vector<Policy> all = expert_policies(m, kThree), pick;
    for (int b : which)
        pick.push_back(all.at(b));
    Expected<std::vector<Trajectory>> d = sample_demonstrations(m, pick, n, 50, seed);
    if (!d)
        return {};
    for (Trajectory &t : *d) {
        t.label = which[t.label];
        t.id = first_id++;
    }
    return *d;
}

MemtirlWarmStart warm_from(const MultiTaskResult &r, size_t total)
{
    MemtirlWarmStart w;
    w.theta.resize(r.behaviours[0].theta.size(), static_cast<int>(r.behaviours.size()));
    for (size_t d = 0; d < r.behaviours.size(); ++d)
        w.theta.col(static_cast<int>(d)) = r.behaviours[d].theta;
    w.assignment = r.assignment;
    w.assignment.resize(total, -1);
    return w;
}

// The evidence score of @p r's clustering at its stationary point, converged
// far below the default tolerance (gradient 1e-9): the default stop (1e-5)
// leaves the score uncertain at about 2e-5 relative, as much as two cold runs
// with different seeds differ (docs/learner-daemon.md, "Incremental mode").
double polished_score(const TabularMdp &m, const std::vector<Trajectory> &demos, const MultiTaskResult &r)
{
    MemtirlOptions tight;
    tight.gradient_tolerance = 1e-9;
    tight.theta_iterations = 100;
    tight.max_outer_iterations = 20;
    detail::MemtirlSession session;
    if (!session.prepare(m, demos, tight))
        return std::nan("");
    const int D = static_cast<int>(r.behaviours.size()), N = static_cast<int>(demos.size());
    detail::MemtirlStart s;
    s.x.resize(detail::memtirl_param_dim(m, tight), D);
    for (int d = 0; d < D; ++d) {
        s.x.col(d).head(OM_NUM_FEATURES) = r.behaviours[size_t(d)].theta;
        if (s.x.rows() > OM_NUM_FEATURES)
            s.x(OM_NUM_FEATURES, d) = tight.noise_prior_mean;
    }
    s.v = Eigen::MatrixXd::Constant(D, N, D > 1 ? 1e-6 / (D - 1) : 0.0);
    for (int i = 0; i < N; ++i)
        s.v(r.assignment[size_t(i)], i) = D > 1 ? 1.0 - 1e-6 : 1.0;
    int iterations = 0;
    Expected<detail::MemtirlRefined> p = session.refine(s, false, 0, {}, &iterations);
    return p ? p->result.objective : std::nan("");
}

void append(std::vector<Trajectory> &a, const std::vector<Trajectory> &b) { a.insert(a.end(), b.begin(), b.end()); }

} // namespace

TEST(Incremental, WarmUpdateMatchesTheColdRunOnTheSameData)
{
    const TabularMdp m = onion();
    for (uint64_t seed : {3u, 11u}) {
        std::vector<Trajectory> demos = stream(m, {0, 1}, 48, seed, 0);
        Expected<MultiTaskResult> first = memtirl_learn(m, demos, MemtirlOptions{});
        ASSERT_TRUE(first) << first.error();
        append(demos, stream(m, {0, 1}, 16, seed + 100, 48));
        Expected<MultiTaskResult> warm = memtirl_learn_warm(m, demos, MemtirlOptions{}, warm_from(*first, demos.size()));
        Expected<MultiTaskResult> cold = memtirl_learn(m, demos, MemtirlOptions{});
        ASSERT_TRUE(warm && cold) << warm.error() << cold.error();
        // The same clusters at the same stationary point: both converged
        // tightly score within 1e-6 (relative) of each other; or a different
        // clustering that scores higher.
        const double ari = *adjusted_rand_index(warm->assignment, cold->assignment);
        if (ari == 1.0) {
            const double pw = polished_score(m, demos, *warm), pc = polished_score(m, demos, *cold);
            EXPECT_LE(std::fabs(pw - pc), 1e-6 * std::fabs(pc)) << "seed " << seed << ": " << pw << " vs " << pc;
            // As reported (default tolerance), both are that score to within
            // the tolerance's uncertainty.
            EXPECT_LE(std::fabs(warm->objective - pc), 1e-4 * std::fabs(pc)) << "seed " << seed;
            EXPECT_LE(std::fabs(cold->objective - pc), 1e-4 * std::fabs(pc)) << "seed " << seed;
        } else {
            EXPECT_GT(warm->objective, cold->objective) << "seed " << seed;
        }
        EXPECT_EQ(warm->behaviours.size(), 2u);
        EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), warm->assignment), 1.0);
    }
}

TEST(Incremental, ABehaviourThatAppearsMidStreamIsFound)
{
    const TabularMdp m = onion();
    std::vector<Trajectory> demos = stream(m, {0, 1}, 64, 5, 0);
    Expected<MultiTaskResult> first = memtirl_learn(m, demos, MemtirlOptions{});
    ASSERT_TRUE(first) << first.error();
    ASSERT_EQ(first->behaviours.size(), 2u);
    append(demos, stream(m, {2}, 16, 6, 64));
    MemtirlWarmReport rep;
    Expected<MultiTaskResult> warm =
        memtirl_learn_warm(m, demos, MemtirlOptions{}, warm_from(*first, demos.size()), {}, &rep);
    ASSERT_TRUE(warm) << warm.error();
    EXPECT_EQ(warm->behaviours.size(), 3u);
    EXPECT_EQ(rep.splits_accepted, 1);
    EXPECT_GE(rep.splits_tried, 1);
    EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), warm->assignment), 1.0);
}

TEST(Incremental, ABehaviourThatStopsAppearingKeepsItsCluster)
{
    const TabularMdp m = onion();
    std::vector<Trajectory> demos = stream(m, {0, 1}, 32, 8, 0);
    Expected<MultiTaskResult> first = memtirl_learn(m, demos, MemtirlOptions{});
    ASSERT_TRUE(first && first->behaviours.size() == 2u);
    append(demos, stream(m, {0}, 48, 9, 32)); // only the first behaviour from now on
    Expected<MultiTaskResult> warm = memtirl_learn_warm(m, demos, MemtirlOptions{}, warm_from(*first, demos.size()));
    ASSERT_TRUE(warm) << warm.error();
    EXPECT_EQ(warm->behaviours.size(), 2u);
    EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), warm->assignment), 1.0);
}

// A warm start whose one behaviour is split over two clusters (as a split
// kept on thin evidence would leave it): the removal moves merge them back.
// The deletion that merges the duplicates must pass the warm update's screen
// of deletions (Ascent::screen_deletion), the one that merges two behaviours
// must not, so exactly the two behaviours remain.
TEST(Incremental, TheRemovalMovesMergeAClusterThatDuplicatesABehaviour)
{
    const TabularMdp m = onion();
    for (uint64_t seed : {4u, 21u}) {
        std::vector<Trajectory> demos = stream(m, {0, 1}, 48, seed, 0);
        Expected<MultiTaskResult> first = memtirl_learn(m, demos, MemtirlOptions{});
        ASSERT_TRUE(first && first->behaviours.size() == 2u);
        append(demos, stream(m, {0, 1}, 16, seed + 50, 48));
        MemtirlWarmStart w = warm_from(*first, demos.size());
        w.theta.conservativeResize(Eigen::NoChange, 3);
        w.theta.col(2) = w.theta.col(0) * 1.05;
        for (size_t i = 0, k = 0; i < 48; ++i)
            if (w.assignment[i] == 0 && k++ % 2 == 1)
                w.assignment[i] = 2;
        w.removal_moves = true;
        w.split_tries = 0;
        MemtirlWarmReport rep;
        Expected<MultiTaskResult> warm = memtirl_learn_warm(m, demos, MemtirlOptions{}, w, {}, &rep);
        ASSERT_TRUE(warm) << warm.error();
        EXPECT_TRUE(rep.removal_ran);
        EXPECT_EQ(warm->behaviours.size(), 2u) << "seed " << seed;
        EXPECT_DOUBLE_EQ(*adjusted_rand_index(labels_of(demos), warm->assignment), 1.0) << "seed " << seed;
    }
}

// refine's bar: a state is reported below it only when its full score is,
// and the value then returned bounds that score from above (the Occam
// factors it skips are each <= 0).
TEST(Incremental, RefineReportsBelowTheBarOnlyForAStateThatIsBelowIt)
{
    const TabularMdp m = onion();
    std::vector<Trajectory> demos = stream(m, {0, 1}, 32, 7, 0);
    Expected<MultiTaskResult> first = memtirl_learn(m, demos, MemtirlOptions{});
    ASSERT_TRUE(first && first->behaviours.size() == 2u);
    detail::MemtirlSession session;
    ASSERT_TRUE(session.prepare(m, demos, MemtirlOptions{}));
    detail::MemtirlStart s;
    const int K = OM_NUM_FEATURES, N = static_cast<int>(demos.size());
    s.x = Eigen::MatrixXd::Zero(detail::memtirl_param_dim(m, MemtirlOptions{}), 3);
    s.x.topLeftCorner(K, 1) = first->behaviours[0].theta;
    s.x.block(0, 1, K, 1) = first->behaviours[1].theta;
    if (s.x.rows() > K)
        s.x.row(K).setConstant(MemtirlOptions{}.noise_prior_mean);
    s.v = Eigen::MatrixXd::Constant(3, N, 1e-6 / 2);
    for (int i = 0; i < N; ++i)
        s.v(i % 5 == 0 ? 2 : first->assignment[size_t(i)], i) = 1.0 - 1e-6;
    int it = 0;
    Expected<detail::MemtirlRefined> full = session.refine(s, false, 3, {}, &it);
    ASSERT_TRUE(full) << full.error();
    EXPECT_FALSE(full->below_bar);
    const double score = full->result.objective, eps = 1e-9 * std::fabs(score);
    Expected<detail::MemtirlRefined> under = session.refine(s, false, 3, {}, &it, score - eps);
    ASSERT_TRUE(under) << under.error();
    EXPECT_FALSE(under->below_bar);
    EXPECT_NEAR(under->result.objective, score, eps);
    Expected<detail::MemtirlRefined> over = session.refine(s, false, 3, {}, &it, score + eps);
    ASSERT_TRUE(over) << over.error();
    EXPECT_TRUE(over->below_bar);
    EXPECT_GE(over->result.objective, score - eps);
    EXPECT_LE(over->result.objective, score + eps);
}

TEST(Incremental, BadWarmStartsAreRefused)
{
    const TabularMdp m = onion();
    std::vector<Trajectory> demos = stream(m, {0, 1}, 8, 1, 0);
    MemtirlWarmStart w;
    w.theta = Eigen::MatrixXd::Zero(OM_NUM_FEATURES, 2);
    w.assignment.assign(7, 0); // one short
    EXPECT_FALSE(memtirl_learn_warm(m, demos, MemtirlOptions{}, w));
    w.assignment.assign(8, 2); // no behaviour 2
    EXPECT_FALSE(memtirl_learn_warm(m, demos, MemtirlOptions{}, w));
    w.assignment.assign(8, -1);
    w.theta(0, 0) = std::nan("");
    EXPECT_FALSE(memtirl_learn_warm(m, demos, MemtirlOptions{}, w));
    w.theta = Eigen::MatrixXd::Zero(3, 2);
    EXPECT_FALSE(memtirl_learn_warm(m, demos, MemtirlOptions{}, w));
}
