// The daemon's incremental mode without a bus: the update rule, the warm
// start taken from a model, and the change report against the parent.
#include <gtest/gtest.h>

#include "memtirl/daemon/incremental.hpp"

using namespace memtirl::daemon;

namespace {

memtirl::learned_behaviour_t behaviour(std::vector<double> w, std::vector<int8_t> policy)
{
    memtirl::learned_behaviour_t b{};
    b.num_features = int32_t(w.size());
    b.weights = std::move(w);
    b.num_states = int32_t(policy.size());
    b.policy = std::move(policy);
    return b;
}

memtirl::learned_model_t model(int64_t id, std::vector<memtirl::learned_behaviour_t> bs, std::vector<int64_t> ids,
                               std::vector<int32_t> assignment)
{
    memtirl::learned_model_t m{};
    m.model_id = id;
    m.num_behaviours = int32_t(bs.size());
    m.behaviours = std::move(bs);
    m.num_demos = int32_t(ids.size());
    m.demo_ids = std::move(ids);
    m.assignment = std::move(assignment);
    return m;
}

} // namespace

TEST(Incremental, UpdateRule)
{
    EXPECT_FALSE(update_due(0, 16, 1e9, 1));  // nothing new: never
    EXPECT_FALSE(update_due(15, 16, 0.0, 0));
    EXPECT_TRUE(update_due(16, 16, 0.0, 0));
    EXPECT_FALSE(update_due(3, 16, 29.9, 30));
    EXPECT_TRUE(update_due(3, 16, 30.0, 30));
    EXPECT_FALSE(update_due(3, 0, 1e9, 0));   // neither rule set
}

TEST(Incremental, ChangeAgainstTheParentMatchesBehavioursByTheirDemonstrations)
{
    // Parent: behaviours A (demos 1, 2, 3) and B (4, 5). Child, with its
    // behaviours in the other order: B' = {4, 5, 3}, A' = {1, 2}, and a new
    // one C = {6, 7}; demo 3 moved from A to B.
    auto parent = model(7, {behaviour({1.0, 0.0}, {0, 1, 1}), behaviour({0.0, 1.0}, {2, 2, -1})}, {1, 2, 3, 4, 5},
                        {0, 0, 0, 1, 1});
    auto child = model(9,
                       {behaviour({0.0, 1.25}, {2, 1, -1}), behaviour({0.9, 0.0}, {0, 1, 1}),
                        behaviour({5.0, 5.0}, {1, 1, 1})},
                       {1, 2, 3, 4, 5, 6, 7}, {1, 1, 0, 0, 0, 2, 2});
    ModelChange c = compare_models(parent, child);
    EXPECT_EQ(c.parent_model_id, 7);
    EXPECT_EQ(c.demos_added, 2);
    EXPECT_EQ(c.demos_moved, 1);
    EXPECT_DOUBLE_EQ(c.max_weight_change, 0.25);
    EXPECT_EQ(c.policy_states_changed, 1);
    EXPECT_EQ(c.behaviours_added, 1);
    EXPECT_EQ(c.behaviours_removed, 0);

    // The other way round: C has no counterpart, so one behaviour is removed
    // and the demonstrations the parent did not see are not "added".
    ModelChange back = compare_models(child, parent);
    EXPECT_EQ(back.demos_added, 0);
    EXPECT_EQ(back.behaviours_removed, 1);
    EXPECT_EQ(back.demos_moved, 1);

    ModelChange same = compare_models(parent, parent);
    EXPECT_EQ(same.demos_moved + same.demos_added + same.policy_states_changed + same.behaviours_added, 0);
    EXPECT_EQ(same.max_weight_change, 0.0);
}

TEST(Incremental, WarmStartFromAModel)
{
    auto parent = model(3, {behaviour({1.0, 2.0}, {0}), behaviour({3.0, 4.0}, {1})}, {10, 11, 12}, {1, 0, 1});
    auto w = warm_start_from(parent, {12, 99, 10, 11});
    ASSERT_EQ(w.theta.rows(), 2);
    ASSERT_EQ(w.theta.cols(), 2);
    EXPECT_EQ(w.theta(1, 0), 2.0);
    EXPECT_EQ(w.theta(0, 1), 3.0);
    EXPECT_EQ(w.assignment, (std::vector<int>{1, -1, 1, 0}));
    auto empty = warm_start_from(model(4, {}, {}, {}), {1, 2});
    EXPECT_EQ(empty.theta.size(), 0);
    EXPECT_EQ(empty.assignment, (std::vector<int>{-1, -1}));
}
