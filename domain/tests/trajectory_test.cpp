#include <gtest/gtest.h>

#include <vector>

extern "C" {
#include "memtirl/trajectory.h"
}

namespace {

TEST(Rng, SameSeedSameStreamDifferentSeedDifferentStream)
{
    om_rng_t a, b, c;
    om_rng_seed(&a, 42);
    om_rng_seed(&b, 42);
    om_rng_seed(&c, 43);
    int differ = 0;
    for (int i = 0; i < 100; ++i) {
        uint64_t x = om_rng_next(&a);
        EXPECT_EQ(x, om_rng_next(&b));
        differ += x != om_rng_next(&c);
    }
    EXPECT_GT(differ, 95);
}

TEST(Rng, UniformAndBelowAreInRangeAndRoughlyUniform)
{
    om_rng_t r;
    om_rng_seed(&r, 7);
    int counts[5] = {0};
    for (int i = 0; i < 50000; ++i) {
        double u = om_rng_uniform(&r);
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        uint32_t k = om_rng_below(&r, 5);
        ASSERT_LT(k, 5u);
        counts[k]++;
    }
    for (int c : counts)
        EXPECT_NEAR(c, 10000, 500);  // > 5 sigma
    double w[3] = {0.0, 3.0, 1.0};
    int hits[3] = {0};
    for (int i = 0; i < 40000; ++i)
        hits[om_rng_categorical(&r, w, 3)]++;
    EXPECT_EQ(hits[0], 0);
    EXPECT_NEAR(hits[1] / 40000.0, 0.75, 0.015);
    double zero[2] = {0.0, 0.0};
    EXPECT_EQ(om_rng_categorical(&r, zero, 2), -1);
}

TEST(Sampler, TrajectoriesAreValidAndDeterministic)
{
    // Uniform over admissible actions: every sampled step must be possible.
    std::vector<double> policy(OM_NUM_STATES * OM_NUM_ACTIONS, 1.0);
    const int T = 200;
    std::vector<int32_t> s1(T + 1), a1(T), s2(T + 1), a2(T);
    om_rng_t r1, r2;
    om_rng_seed(&r1, 5);
    om_rng_seed(&r2, 5);
    ASSERT_EQ(om_sample_trajectory(policy.data(), om_start_state(), T, &r1, s1.data(), a1.data()), 0);
    ASSERT_EQ(om_sample_trajectory(policy.data(), om_start_state(), T, &r2, s2.data(), a2.data()), 0);
    EXPECT_EQ(s1, s2);
    EXPECT_EQ(a1, a2);
    EXPECT_EQ(om_trajectory_check(s1.data(), a1.data(), T), 0);
    // Corrupt one step: the checker names it.
    a1[10] = OM_ACT_PLACE_ON_CONVEYOR;
    if (om_action_admissible(s1[10], a1[10]) &&
        om_transition_prob(s1[10], a1[10], s1[11]) > 0)
        a1[10] = 99;
    EXPECT_EQ(om_trajectory_check(s1.data(), a1.data(), T), 11);
    s1[3] = 500;
    EXPECT_EQ(om_trajectory_check(s1.data(), a1.data(), T), -4);
}

TEST(Sampler, EmpiricalTransitionFrequenciesMatchTheModel)
{
    om_rng_t r;
    om_rng_seed(&r, 11);
    const int s = om_start_state();
    const int n = 200000;
    int stay = 0;
    for (int i = 0; i < n; ++i)
        stay += om_sample_next_state(s, OM_ACT_PICK, &r) == s;
    EXPECT_NEAR(stay / double(n), 0.05, 0.003);
    EXPECT_EQ(om_sample_next_state(s, OM_ACT_PLACE_IN_BIN, &r), -1);
}

TEST(Sampler, PolicyFromTable)
{
    int8_t table[OM_NUM_STATES];
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        int acts[OM_NUM_ACTIONS];
        om_admissible_actions(s, acts);
        table[s] = (int8_t)acts[0];
    }
    std::vector<double> policy(OM_NUM_STATES * OM_NUM_ACTIONS);
    om_policy_from_table(table, policy.data());
    for (int s = 0; s < OM_NUM_STATES; ++s)
        for (int a = 0; a < OM_NUM_ACTIONS; ++a)
            EXPECT_EQ(policy[s * OM_NUM_ACTIONS + a], a == table[s] ? 1.0 : 0.0);
}

}  // namespace
