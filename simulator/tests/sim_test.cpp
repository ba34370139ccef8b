// Unit tests of the simulator library: physics, macro-actions, sensing,
// the workspace map and robustness, all in process.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "memtirl/sim/octomap_c.h"
#include "memtirl/sim/sim.h"

namespace {

struct OdeEnv : ::testing::Environment {
    void SetUp() override { ASSERT_EQ(sim_global_init(), 0); }
    void TearDown() override { sim_global_shutdown(); }
};
const auto *const kEnv = ::testing::AddGlobalTestEnvironment(new OdeEnv);

struct SimPtr {
    explicit SimPtr(const sim_config_t &c) : s(sim_create(&c)) {}
    ~SimPtr() { sim_destroy(s); }
    SimPtr(const SimPtr &) = delete;
    SimPtr &operator=(const SimPtr &) = delete;
    sim_t *s;
};

sim_config_t config(uint64_t seed = 7)
{
    sim_config_t c;
    sim_config_default(&c);
    c.seed = seed;
    c.batch_window = 300.0; // long enough that no test is cut by a batch end
    return c;
}

int64_t g_id = 1;

// Runs one macro-action to its end and returns the result.
memtirl_arm_result_t run(sim_t *s, int action, int32_t target, double max_s = 120.0)
{
    memtirl_arm_result_t r;
    std::memset(&r, 0, sizeof r);
    if (sim_command(s, g_id++, action, target, &r) == 1)
        return r;
    const double t_end = sim_time(s) + max_s;
    while (sim_time(s) < t_end) {
        if (sim_step(s) & SIM_EV_RESULT)
            return *sim_last_result(s);
    }
    ADD_FAILURE() << "no result within " << max_s << " s";
    return r;
}

void steps(sim_t *s, double seconds)
{
    const double t_end = sim_time(s) + seconds;
    while (sim_time(s) < t_end)
        sim_step(s);
}

std::vector<int32_t> ids(sim_t *s)
{
    int32_t buf[SIM_MAX_ONIONS_PER_BATCH];
    const int n = sim_onion_ids(s, buf, SIM_MAX_ONIONS_PER_BATCH);
    return std::vector<int32_t>(buf, buf + n);
}

const memtirl_onion_t *onion_in(const memtirl_world_state_t &ws, int32_t id)
{
    for (int i = 0; i < ws.num_onions; ++i)
        if (ws.onions[i].id == id)
            return &ws.onions[i];
    return nullptr;
}

constexpr int OK = MEMTIRL_ARM_RESULT_T_STATUS_OK;

} // namespace

TEST(Kinematics, InverseThenForwardIsIdentity)
{
    const double pts[][3] = {{0.0, -0.30, 1.15}, {0.2, 0.07, 0.875}, {-0.3, -0.08, 0.9}, {0.3, -0.55, 1.15}};
    for (const auto &p : pts) {
        double q[5], back[3];
        ASSERT_EQ(sim_arm_ik(p, 0.3, q), 0);
        sim_arm_fk(q, back);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(back[k], p[k], 1e-9);
    }
    const double far[3] = {0.55, 0.20, 0.875};
    double q[5];
    EXPECT_EQ(sim_arm_ik(far, 0.0, q), -1);
}

TEST(Physics, OnionOnBeltMovesAtBeltSpeed)
{
    for (int sleep = 0; sleep <= 1; ++sleep) {
        sim_config_t c = config();
        c.sleep_resting_onions = sleep;
        SimPtr sim(c);
        ASSERT_NE(sim.s, nullptr);
        steps(sim.s, 1.0); // settle
        const auto id = ids(sim.s).at(0);
        double p0[3], p1[3], v[3];
        ASSERT_EQ(sim_onion_pose(sim.s, id, p0, nullptr, nullptr), 0);
        steps(sim.s, 5.0);
        ASSERT_EQ(sim_onion_pose(sim.s, id, p1, nullptr, v), 0);
        const double speed = (p1[0] - p0[0]) / 5.0;
        EXPECT_NEAR(speed, c.belt_speed, 0.05 * c.belt_speed) << "sleep " << sleep;
        EXPECT_NEAR(p1[1], p0[1], 1e-4);
        EXPECT_NEAR(p1[2], SIM_BELT_TOP + SIM_ONION_RADIUS, 2e-3);
    }
}

TEST(Physics, SameSeedSameTrajectories)
{
    sim_config_t c = config(42);
    SimPtr a(c), b(c);
    ASSERT_NE(a.s, nullptr);
    ASSERT_NE(b.s, nullptr);
    // Placing may fail physically (the onion can slip off the cup); the two
    // runs must agree on it like on everything else.
    std::vector<int> place_status;
    for (sim_t *s : {a.s, b.s}) {
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status, OK);
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1).status, OK);
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, -1).status, OK);
        place_status.push_back(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR, -1).status);
        steps(s, 2.0);
    }
    EXPECT_EQ(place_status[0], place_status[1]);
    ASSERT_DOUBLE_EQ(sim_time(a.s), sim_time(b.s));
    const auto ia = ids(a.s), ib = ids(b.s);
    ASSERT_EQ(ia, ib);
    for (auto id : ia) {
        double pa[3], pb[3], qa[4], qb[4];
        ASSERT_EQ(sim_onion_pose(a.s, id, pa, qa, nullptr), 0);
        ASSERT_EQ(sim_onion_pose(b.s, id, pb, qb, nullptr), 0);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(pa[k], pb[k], 1e-9);
        for (int k = 0; k < 4; ++k)
            EXPECT_NEAR(qa[k], qb[k], 1e-9);
    }
    // A different seed gives a different world.
    SimPtr d(config(43));
    double pa[3], pd[3];
    sim_onion_pose(a.s, ia[0], pa, nullptr, nullptr);
    sim_onion_pose(d.s, ids(d.s)[0], pd, nullptr, nullptr);
    EXPECT_GT(std::fabs(pa[1] - pd[1]) + std::fabs(pa[0] - pd[0]), 1e-6);
}

TEST(MacroActions, PickInspectPlaceAndBin)
{
    SimPtr sim(config());
    sim_t *s = sim.s;
    const int32_t id = ids(s).at(3);
    auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id);
    ASSERT_EQ(r.status, OK) << r.detail;
    EXPECT_EQ(r.target_onion, id);
    EXPECT_GT(r.duration, 1.0);
    memtirl_world_state_t ws;
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.held_onion, id);
    EXPECT_EQ(ws.gripper_location, MEMTIRL_WORLD_STATE_T_GRIPPER_HOME);
    EXPECT_EQ(onion_in(ws, id)->location, MEMTIRL_ONION_T_LOCATION_HELD_HOME);
    // The onion really is in the gripper, above the belt.
    double p[3], g[3];
    sim_onion_pose(s, id, p, nullptr, nullptr);
    sim_gripper_position(s, g);
    EXPECT_LT(std::hypot(p[0] - g[0], p[1] - g[1]), 0.01);
    EXPECT_GT(p[2], SIM_BELT_TOP + 0.2);

    r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1);
    ASSERT_EQ(r.status, OK) << r.detail;
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.gripper_location, MEMTIRL_WORLD_STATE_T_GRIPPER_IN_FRONT);
    EXPECT_EQ(onion_in(ws, id)->location, MEMTIRL_ONION_T_LOCATION_IN_FRONT);
    EXPECT_NE(onion_in(ws, id)->prediction, MEMTIRL_ONION_T_PREDICTION_UNKNOWN);

    r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR, -1);
    ASSERT_EQ(r.status, OK) << r.detail;
    steps(s, 1.0);
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.held_onion, -1);
    EXPECT_EQ(ws.gripper_location, MEMTIRL_WORLD_STATE_T_GRIPPER_CONVEYOR);
    EXPECT_EQ(onion_in(ws, id)->location, MEMTIRL_ONION_T_LOCATION_PLACED);
    sim_onion_pose(s, id, p, nullptr, nullptr);
    EXPECT_NEAR(p[2], SIM_BELT_TOP + SIM_ONION_RADIUS, 3e-3);

    ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id).status, OK);
    r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, id);
    ASSERT_EQ(r.status, OK) << r.detail;
    sim_world_state(s, &ws);
    EXPECT_EQ(onion_in(ws, id)->location, MEMTIRL_ONION_T_LOCATION_IN_BIN);
    EXPECT_EQ(ws.gripper_location, MEMTIRL_WORLD_STATE_T_GRIPPER_BIN);
    // A binned onion cannot be picked again.
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id).status, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE);
}

TEST(MacroActions, FailuresHaveTheRightReason)
{
    SimPtr sim(config());
    sim_t *s = sim.s;
    const auto all = ids(s);
    // Out of reach: far corner of the belt.
    ASSERT_EQ(sim_onion_set_position(s, all[0], 0.55, 0.17), 0);
    steps(s, 0.2);
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, all[0]).status, MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE);
    // Nothing held.
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, -1).status,
              MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1).status,
              MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    // Unknown action and onion ids that never existed.
    EXPECT_EQ(run(s, 9, -1).status, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    EXPECT_EQ(run(s, -1, -1).status, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, 9999).status, MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    // No list before a roll.
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST, -1).status,
              MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
    // Busy while a macro-action runs.
    memtirl_arm_result_t r;
    ASSERT_EQ(sim_command(s, g_id++, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, all[2], &r), 0);
    ASSERT_EQ(sim_command(s, g_id++, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, all[3], &r), 1);
    EXPECT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_BUSY);
    // The onion leaves the belt (over its end, into the catch area) during
    // the approach. (Batches no longer vanish: onions leave physically.)
    steps(s, 0.5);
    ASSERT_EQ(sim_onion_set_position(s, all[2], SIM_BELT_X_MAX + 0.03, 0.0), 0);
    memtirl_arm_result_t gone{};
    for (int k = 0; k < 5000 && !(sim_step(s) & SIM_EV_RESULT); ++k) {
    }
    gone = *sim_last_result(s);
    EXPECT_EQ(gone.status, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE) << gone.detail;
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, all[2]).status, MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE);
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, all[2]).status,
              MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE);
    // It fell into the catch area and stays in the world.
    steps(s, 2.0);
    double p[3];
    ASSERT_EQ(sim_onion_pose(s, all[2], p, nullptr, nullptr), 0);
    EXPECT_GT(p[0], SIM_BELT_X_MAX);
    EXPECT_LT(p[2], SIM_BELT_TOP - 0.2);
    EXPECT_EQ(sim_counters(s)->onions_caught, 1);
}

TEST(MacroActions, RollRotatesOnionsAndMakesAList)
{
    SimPtr sim(config(3));
    sim_t *s = sim.s;
    steps(s, 0.5);
    const auto all = ids(s);
    std::vector<std::array<double, 4>> q0;
    for (auto id : all) {
        std::array<double, 4> q{};
        sim_onion_pose(s, id, nullptr, q.data(), nullptr);
        q0.push_back(q);
    }
    memtirl_world_state_t ws;
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.list_status, MEMTIRL_WORLD_STATE_T_LIST_UNAVAILABLE);
    auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1);
    ASSERT_EQ(r.status, OK) << r.detail;
    double turned = 0;
    int on_belt = 0;
    for (size_t i = 0; i < all.size(); ++i) {
        std::array<double, 4> q{};
        if (sim_onion_pose(s, all[i], nullptr, q.data(), nullptr) != 0)
            continue;
        const double dot = std::fabs(q[0] * q0[i][0] + q[1] * q0[i][1] + q[2] * q0[i][2] + q[3] * q0[i][3]);
        turned += 2.0 * std::acos(std::min(1.0, dot));
        on_belt++;
    }
    ASSERT_GT(on_belt, 5);
    EXPECT_GT(turned / on_belt, 30.0 * M_PI / 180.0) << "the roll should really turn the onions";
    sim_world_state(s, &ws);
    int flagged = 0;
    for (int i = 0; i < ws.num_onions; ++i) {
        if (ws.onions[i].location == MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR) {
            EXPECT_NE(ws.onions[i].prediction, MEMTIRL_ONION_T_PREDICTION_UNKNOWN);
            flagged += ws.onions[i].prediction == MEMTIRL_ONION_T_PREDICTION_BLEMISHED;
        }
    }
    EXPECT_EQ(ws.list_length, flagged);
    EXPECT_EQ(ws.list_status, flagged ? MEMTIRL_WORLD_STATE_T_LIST_NOT_EMPTY : MEMTIRL_WORLD_STATE_T_LIST_EMPTY);
    EXPECT_EQ(ws.gripper_location, MEMTIRL_WORLD_STATE_T_GRIPPER_HOME); // back where it started
    // Claiming walks the list in order; claiming from an empty list discards it.
    const std::vector<int32_t> list(ws.blemished_list, ws.blemished_list + ws.list_length);
    for (auto expect : list) {
        r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST, -1);
        ASSERT_EQ(r.status, OK);
        EXPECT_EQ(r.target_onion, expect);
        EXPECT_NEAR(r.duration, 0.0, 1e-9);
    }
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.list_length, 0);
    if (!list.empty()) { // the last claimed onion is not binned yet
        EXPECT_EQ(ws.list_status, MEMTIRL_WORLD_STATE_T_LIST_NOT_EMPTY);
    }
    r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST, -1);
    EXPECT_EQ(r.status, OK);
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.list_status, MEMTIRL_WORLD_STATE_T_LIST_UNAVAILABLE);
}

// The stream: the first batch lies in the cell, the next is fed upstream
// and carried in, onions that nobody takes fall off the belt's end into the
// catch area, and a batch's result goes out once all its onions are
// resolved. Nothing vanishes.
TEST(Batches, FedUpstreamCarriedInAndCaughtAtTheEnd)
{
    sim_config_t c = config(2);
    c.belt_speed = 0.03;
    c.batch_window = 20.0;
    c.num_batches = 2;
    SimPtr sim(c);
    const auto first = ids(sim.s);
    ASSERT_EQ(first.size(), 8u);
    EXPECT_EQ(sim_ground_truth(sim.s)->batch_id, 1);
    int ends = 0, starts = 0;
    std::vector<int32_t> second;
    while (sim_time(sim.s) < 90.0 && !sim_finished(sim.s)) {
        const int ev = sim_step(sim.s);
        starts += (ev & SIM_EV_BATCH_START) != 0;
        if (ev & SIM_EV_BATCH_START) {
            EXPECT_NEAR(sim_time(sim.s), 20.0, 0.01);
            const memtirl_ground_truth_t *g = sim_ground_truth(sim.s);
            second.assign(g->onion_id, g->onion_id + g->num_onions);
            // Fed upstream of the cell: not yet shown.
            for (auto id : second) {
                double p[3];
                ASSERT_EQ(sim_onion_pose(sim.s, id, p, nullptr, nullptr), 0);
                EXPECT_LT(p[0], SIM_WINDOW_X_MIN);
            }
            EXPECT_EQ(ids(sim.s).size(), 8u);
        }
        if (ev & SIM_EV_BATCH_END) {
            ends++;
            const memtirl_batch_result_t *b = sim_last_batch_result(sim.s);
            EXPECT_EQ(b->batch_id, ends);
            EXPECT_EQ(b->num_onions, 8);
            int blem = 0;
            for (int i = 0; i < b->num_onions; ++i) {
                blem += b->blemished[i];
                EXPECT_EQ(b->final_location[i], MEMTIRL_ONION_T_LOCATION_GONE);
                double p[3];
                ASSERT_EQ(sim_onion_pose(sim.s, b->onion_id[i], p, nullptr, nullptr), 0) << "still in the world";
                EXPECT_TRUE(p[0] > SIM_BELT_X_MAX || p[2] < SIM_BELT_TOP) << "off the belt's end";
            }
            EXPECT_EQ(blem, 4);
        }
    }
    EXPECT_EQ(starts, 1);
    EXPECT_EQ(ends, 2);
    EXPECT_TRUE(sim_finished(sim.s));
    EXPECT_EQ(sim_batch_id(sim.s), 2);
    EXPECT_EQ(sim_counters(sim.s)->onions_caught, 16);
    EXPECT_EQ(sim_counters(sim.s)->onions_impossible, 0);
    EXPECT_TRUE(ids(sim.s).empty());
    // Every onion lies in the catch tray (x 0.45-0.90, floor at z = 0.40),
    // none through it.
    steps(sim.s, 3.0);
    for (int32_t id = 0; id < 16; ++id) {
        double p[3];
        ASSERT_EQ(sim_onion_pose(sim.s, id, p, nullptr, nullptr), 0);
        EXPECT_GT(p[0], 0.45);
        EXPECT_LT(p[0], 0.90);
        EXPECT_NEAR(p[2], 0.40 + SIM_ONION_RADIUS, 0.08) << "onion " << id;
        EXPECT_GT(p[2], 0.40 + SIM_ONION_RADIUS - 0.005) << "onion " << id;
    }
}

// Any allowed --onions fits on the belt, in the cell at the start and in the
// feed (16 used to spawn four onions past the belt's upstream end).
TEST(Batches, EveryAllowedBatchSizeFits)
{
    for (int n : {1, 8, 13, 16}) {
        sim_config_t c = config(5);
        c.onions_per_batch = n;
        c.batch_window = 46.0;
        SimPtr sim(c);
        ASSERT_EQ(ids(sim.s).size(), static_cast<size_t>(n));
        ASSERT_EQ(sim_new_batch(sim.s), 0);
        steps(sim.s, 1.0);
        const auto shown = ids(sim.s);
        EXPECT_EQ(shown.size(), static_cast<size_t>(n)) << n << " onions";
        const int32_t last = sim_ground_truth(sim.s)->onion_id[n - 1];
        for (int32_t id = 0; id <= last; ++id) {
            double p[3];
            ASSERT_EQ(sim_onion_pose(sim.s, id, p, nullptr, nullptr), 0) << n << " onions, onion " << id;
            EXPECT_NEAR(p[2], SIM_BELT_TOP + SIM_ONION_RADIUS, 3e-3) << n << " onions, onion " << id;
            EXPECT_GT(p[0], SIM_FEED_X_MIN);
            EXPECT_LT(p[0], SIM_BELT_X_MAX);
        }
    }
}

// A new batch does not take the held onion away (it used to vanish with its
// batch): the arm places it and rolls as usual.
TEST(MacroActions, HeldOnionSurvivesTheNextBatch)
{
    SimPtr sim(config(4));
    sim_t *s = sim.s;
    const int32_t id = ids(s).at(1);
    ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id).status, OK);
    memtirl_arm_result_t r;
    ASSERT_EQ(sim_command(s, g_id++, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR, -1, &r), 0);
    steps(s, 0.5);
    ASSERT_EQ(sim_new_batch(s), 0);
    for (int k = 0; k < 60000 && !(sim_step(s) & SIM_EV_RESULT); ++k) {
    }
    EXPECT_EQ(sim_last_result(s)->status, OK) << sim_last_result(s)->detail;
    memtirl_world_state_t ws;
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.held_onion, -1);
    EXPECT_EQ(onion_in(ws, id)->location, MEMTIRL_ONION_T_LOCATION_PLACED);
    EXPECT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status, OK);
}

// The roll's palm pass pushes the onions downstream as it turns them
// (docs/simulator.md quotes the range this prints).
TEST(MacroActions, RollShovesOnionsDownstream)
{
    double lo = 1e9, hi = -1e9, sum = 0;
    int n = 0;
    for (uint64_t seed : {3u, 4u, 5u}) {
        SimPtr sim(config(seed));
        sim_t *s = sim.s;
        steps(s, 0.5);
        const auto all = ids(s);
        std::vector<double> x0;
        for (auto id : all) {
            double p[3];
            sim_onion_pose(s, id, p, nullptr, nullptr);
            x0.push_back(p[0]);
        }
        const double t0 = sim_time(s);
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status, OK);
        const double belt = sim_config(s)->belt_speed * (sim_time(s) - t0);
        for (size_t i = 0; i < all.size(); ++i) {
            double p[3];
            if (sim_onion_pose(s, all[i], p, nullptr, nullptr) != 0 || p[2] < SIM_BELT_TOP)
                continue;
            const double shove = p[0] - x0[i] - belt;
            lo = std::min(lo, shove), hi = std::max(hi, shove), sum += shove, n++;
        }
    }
    ASSERT_GT(n, 15);
    std::printf("roll shove beyond the belt's travel: mean %.3f m, range %.3f..%.3f m over %d onions\n", sum / n,
                lo, hi, n);
    EXPECT_GT(sum / n, 0.0) << "the palm pushes downstream";
    EXPECT_LT(hi, 0.25);
}

TEST(MacroActions, PickAfterRollTakesTheHeadOfTheList)
{
    SimPtr sim(config(3));
    sim_t *s = sim.s;
    ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status, OK);
    memtirl_world_state_t ws;
    sim_world_state(s, &ws);
    ASSERT_GT(ws.list_length, 0) << "seed 3 flags at least one onion";
    const int32_t head = ws.blemished_list[0];
    const int len = ws.list_length;
    const auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, -1);
    ASSERT_EQ(r.status, OK) << r.detail;
    EXPECT_EQ(r.target_onion, head);
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.list_length, len - 1);
    EXPECT_EQ(ws.list_status, MEMTIRL_WORLD_STATE_T_LIST_NOT_EMPTY);
    ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, -1).status, OK);
    sim_world_state(s, &ws);
    EXPECT_EQ(ws.list_status, len > 1 ? MEMTIRL_WORLD_STATE_T_LIST_NOT_EMPTY : MEMTIRL_WORLD_STATE_T_LIST_EMPTY);
}

TEST(MacroActions, RollFailsWithNoOnions)
{
    sim_config_t c = config();
    c.num_batches = 1;
    c.belt_speed = 0.05;
    SimPtr sim(c);
    EXPECT_EQ(sim_new_batch(sim.s), -1) << "the only batch is fed";
    steps(sim.s, 25.0); // all of it rides off the belt's end
    EXPECT_TRUE(sim_finished(sim.s));
    EXPECT_EQ(run(sim.s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status,
              MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE);
}

TEST(Sensing, RollAccuracyFollowsGeometryAndNoise)
{
    // With no noise the overhead camera flags a blemished onion exactly when
    // enough of its patch faces up, and never a good one.
    sim_config_t c = config(11);
    c.roll_miss_rate = 0.0;
    c.roll_false_positive_rate = 0.0;
    SimPtr sim(c);
    ASSERT_EQ(run(sim.s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1).status, OK);
    memtirl_world_state_t ws;
    sim_world_state(sim.s, &ws);
    for (int i = 0; i < ws.num_onions; ++i) {
        const auto &o = ws.onions[i];
        if (o.location != MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR)
            continue;
        const bool visible = sim_onion_visible_blemish(sim.s, o.id) >= c.roll_min_visible;
        EXPECT_EQ(o.prediction == MEMTIRL_ONION_T_PREDICTION_BLEMISHED, visible) << "onion " << o.id;
        if (sim_onion_blemished(sim.s, o.id) == 0) {
            EXPECT_EQ(o.prediction, MEMTIRL_ONION_T_PREDICTION_UNBLEMISHED);
        }
    }
}

TEST(Sensing, CloseInspectionIsNearlyCertain)
{
    sim_config_t c = config(5);
    c.inspect_error_rate = 0.0;
    int right = 0, total = 0;
    for (uint64_t seed = 5; seed < 7; ++seed) {
        c.seed = seed;
        SimPtr sim(c);
        for (auto id : ids(sim.s)) {
            if (run(sim.s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id).status != OK)
                continue;
            ASSERT_EQ(run(sim.s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1).status, OK);
            memtirl_world_state_t ws;
            sim_world_state(sim.s, &ws);
            const int pred = onion_in(ws, id)->prediction;
            right += (pred == MEMTIRL_ONION_T_PREDICTION_BLEMISHED) == (sim_onion_blemished(sim.s, id) == 1);
            total++;
            ASSERT_EQ(run(sim.s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, -1).status, OK);
            if (total >= 8)
                break;
        }
    }
    ASSERT_GE(total, 6);
    EXPECT_EQ(right, total);
}

TEST(OctoMap, MessageRoundTrip)
{
    SimPtr sim(config());
    ASSERT_EQ(sim_update_octomap(sim.s), 0);
    const memtirl_workspace_octomap_t *m = sim_octomap_message(sim.s);
    ASSERT_NE(m, nullptr);
    EXPECT_GT(m->num_bytes, 1000);
    EXPECT_LE(m->num_bytes, MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES);
    const int size = memtirl_workspace_octomap_t_encoded_size(m);
    std::vector<uint8_t> buf(static_cast<size_t>(size));
    ASSERT_EQ(memtirl_workspace_octomap_t_encode(buf.data(), 0, size, m), size);
    memtirl_workspace_octomap_t back;
    ASSERT_EQ(memtirl_workspace_octomap_t_decode(buf.data(), 0, size, &back), size);
    sim_octomap_t *copy = sim_octomap_create(back.resolution);
    ASSERT_EQ(sim_octomap_read(copy, back.data, static_cast<size_t>(back.num_bytes)), 0);
    EXPECT_EQ(sim_octomap_num_leaves(copy), sim_octomap_num_leaves(sim_map(sim.s)));
    // The belt surface is occupied, the air above it is not.
    EXPECT_TRUE(sim_octomap_is_occupied(copy, 0.3, 0.0, SIM_BELT_TOP - 0.004));
    EXPECT_FALSE(sim_octomap_is_occupied(copy, 0.3, 0.0, SIM_BELT_TOP + 0.2));
    for (double x = -0.5; x < 0.5; x += 0.07)
        for (double y = -0.7; y < 0.2; y += 0.05)
            for (double z = 0.56; z < 1.0; z += 0.03)
                EXPECT_EQ(sim_octomap_is_occupied(copy, x, y, z), sim_octomap_is_occupied(sim_map(sim.s), x, y, z));
    memtirl_workspace_octomap_t_decode_cleanup(&back);
    sim_octomap_destroy(copy);
}

TEST(OctoMap, PlannerAvoidsAnUnknownBox)
{
    // A 25 cm box between home and the onion, known only through the map.
    const double box_x = 0.10, box_y = -0.185, box_h = 0.25;
    for (int use_map = 1; use_map >= 0; --use_map) {
        sim_config_t c = config();
        c.plan_with_octomap = use_map;
        SimPtr sim(c);
        sim_t *s = sim.s;
        const int32_t id = ids(s).at(4);
        ASSERT_EQ(sim_onion_set_position(s, id, 0.20, -0.07), 0);
        ASSERT_EQ(sim_add_obstacle(s, box_x, box_y, 0.06, 0.06, box_h), 0);
        ASSERT_EQ(sim_update_octomap(s), 0);
        ASSERT_TRUE(sim_octomap_is_occupied(sim_map(s), box_x, box_y, SIM_BELT_TOP + box_h - 0.004));
        const auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id);
        if (use_map) {
            EXPECT_EQ(r.status, OK) << r.detail;
            EXPECT_GT(sim_last_action_max_z(s), SIM_BELT_TOP + box_h);
            EXPECT_EQ(sim_counters(s)->collisions, 0);
        } else {
            EXPECT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_COLLISION) << r.detail;
        }
    }
}

TEST(Robustness, FiveHundredRandomCommands)
{
    SimPtr sim(config(9));
    sim_t *s = sim.s;
    uint64_t x = 88172645463325252ull;
    auto next = [&x]() { // xorshift: the test needs no domain RNG
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        return x;
    };
    int answered = 0, started = 0;
    for (int i = 0; i < 500; ++i) {
        const int action = static_cast<int>(next() % 12) - 2;
        const int32_t target = static_cast<int32_t>(next() % 40) - 5;
        memtirl_arm_result_t r;
        if (sim_command(s, g_id++, action, target, &r) == 1) {
            answered++;
        } else {
            started++;
            // Let some run for a while, interrupt others with more commands.
            const int n = static_cast<int>(next() % 3000);
            for (int k = 0; k < n; ++k)
                if (sim_step(s) & SIM_EV_RESULT)
                    answered++;
        }
    }
    // Any running action ends (success, failure or timeout) within 70 s.
    const double t_end = sim_time(s) + 70.0;
    while (sim_time(s) < t_end)
        if (sim_step(s) & SIM_EV_RESULT)
            answered++;
    EXPECT_FALSE(sim_arm_busy(s));
    EXPECT_EQ(answered, 500) << "every command gets exactly one answer";
    EXPECT_EQ(sim_counters(s)->commands_received, 500);
    EXPECT_GT(started, 0);
    // Still answering properly.
    const auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1);
    EXPECT_TRUE(r.status == OK || r.status == MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE ||
                r.status == MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND);
}

// A pick aims at the depth camera's estimate of the onion's centre: with a
// perfect estimate every grasp in reach seals; with the estimate 2 cm off
// (per axis, the option's maximum) most miss the cup's 1.5 cm seal radius.
TEST(MacroActions, PickMissesWhenTheCentreEstimateIsOff)
{
    for (const double sigma : {0.0, 0.02}) {
        sim_config_t c = config(11);
        c.pick_position_sigma = sigma;
        SimPtr sim(c);
        sim_t *s = sim.s;
        int ok = 0, missed = 0;
        for (const int32_t id : ids(s)) { // the other failures: out of reach
            if (ok + missed == 5)
                break;
            const auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id);
            if (r.status == OK) {
                ++ok;
                ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, id).status, OK);
            } else if (r.status == MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE &&
                       std::strstr(r.detail, "no seal") != nullptr) {
                ++missed;
            }
        }
        if (sigma == 0.0) {
            EXPECT_EQ(missed, 0);
            EXPECT_GE(ok, 3);
        } else {
            EXPECT_GE(missed, 2) << "ok " << ok;
        }
    }
}

// A place back moves with the belt from its plan to its release, onto the
// free spot with the most room: the placed onion keeps clear of its
// neighbours (before, one carried in from upstream shoved it off the cup).
TEST(MacroActions, PlaceBackKeepsClearOfNeighbours)
{
    sim_config_t c = config(3);
    c.pick_position_sigma = 0.0;
    SimPtr sim(c);
    sim_t *s = sim.s;
    for (int k = 0; k < 3; ++k) {
        const int32_t id = ids(s).at(static_cast<size_t>(2 * k + 1));
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id).status, OK);
        ASSERT_EQ(run(s, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1).status, OK);
        const auto r = run(s, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR, -1);
        ASSERT_EQ(r.status, OK) << r.detail;
        steps(s, 1.0);
        double p[3], q[3];
        ASSERT_EQ(sim_onion_pose(s, id, p, nullptr, nullptr), 0);
        EXPECT_NEAR(p[2], SIM_BELT_TOP + SIM_ONION_RADIUS, 3e-3);
        for (const int32_t other : ids(s)) {
            if (other != id && sim_onion_pose(s, other, q, nullptr, nullptr) == 0 && q[2] > SIM_BELT_TOP) {
                EXPECT_GT(std::hypot(p[0] - q[0], p[1] - q[1]), 2 * SIM_ONION_RADIUS + 0.005) << other;
            }
        }
    }
}
