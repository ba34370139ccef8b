// Unit tests of the executor library with synthetic messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "memtirl/executor.h"
#include "memtirl_arm_result_t.h"

namespace {

// Builds world_state_t messages whose arrays live in the fixture.
struct WorldMsg {
    std::vector<memtirl_onion_t> onions;
    std::vector<int32_t> list;
    memtirl_world_state_t m{};

    WorldMsg()
    {
        m.run_id = 7;
        m.batch_id = 1;
        m.gripper_location = OM_GRIPPER_HOME;
        m.held_onion = -1;
        m.list_status = OM_LIST_UNAVAILABLE;
    }
    void add(int32_t id, int loc, int pred)
    {
        memtirl_onion_t o{};
        o.id = id;
        o.location = (int8_t)loc;
        o.prediction = (int8_t)pred;
        onions.push_back(o);
    }
    memtirl_world_state_t *msg()
    {
        m.num_onions = (int32_t)onions.size();
        m.onions = onions.data();
        m.list_length = (int32_t)list.size();
        m.blemished_list = list.data();
        return &m;
    }
    ex_world_t world()
    {
        ex_world_t w;
        char err[200];
        EXPECT_EQ(ex_world_from_msg(msg(), &w, err, sizeof err), 0) << err;
        return w;
    }
};

int state_of(int onion, int pred, int gripper, int list)
{
    om_state_t f{onion, pred, gripper, list};
    return om_state_encode(&f);
}

ex_focus_t F(int32_t id, int loc = -1, int pred = -1, int from_list = 0)
{
    ex_focus_t f;
    ex_focus_set(&f, id, from_list);
    f.last_location = loc;
    f.last_prediction = pred;
    return f;
}

int map(const ex_world_t &w, ex_focus_t f, const ex_inspected_t *in, int *s)
{
    return ex_map_state(&w, &f, in, s);
}

// A learned model with arrays owned by the fixture.
struct ModelMsg {
    std::vector<std::vector<int8_t>> policies;
    std::vector<std::vector<double>> weights;
    std::vector<std::string> names;
    std::vector<memtirl_learned_behaviour_t> behaviours;
    std::vector<int64_t> demo_ids;
    std::vector<int32_t> assignment;
    memtirl_learned_model_t m{};
    std::string method = "test";
    std::string error = "";

    explicit ModelMsg(int nb = 2)
    {
        for (int b = 0; b < nb; ++b) {
            std::vector<int8_t> p(OM_NUM_STATES);
            for (int s = 0; s < OM_NUM_STATES; ++s) {
                int adm[OM_NUM_ACTIONS];
                int n = om_admissible_actions(s, adm);
                p[s] = (int8_t)(n > 0 ? adm[b % n] : -1);
            }
            policies.push_back(p);
            weights.push_back(std::vector<double>(OM_NUM_FEATURES, 0.1 * (b + 1)));
            names.push_back("behaviour" + std::to_string(b));
        }
        demo_ids = {11, 12, 13};
        assignment = {0, nb > 1 ? 1 : 0, 0};
        m.model_id = 42;
        m.status = MEMTIRL_LEARNED_MODEL_T_STATUS_OK;
    }
    memtirl_learned_model_t *msg()
    {
        behaviours.assign(policies.size(), memtirl_learned_behaviour_t{});
        for (size_t b = 0; b < policies.size(); ++b) {
            behaviours[b].name = const_cast<char *>(names[b].c_str());
            behaviours[b].num_features = (int32_t)weights[b].size();
            behaviours[b].weights = weights[b].data();
            behaviours[b].mixture_weight = 1.0 / policies.size();
            behaviours[b].num_states = (int32_t)policies[b].size();
            behaviours[b].policy = policies[b].data();
        }
        m.method = const_cast<char *>(method.c_str());
        m.error = const_cast<char *>(error.c_str());
        m.num_behaviours = (int32_t)behaviours.size();
        m.behaviours = behaviours.data();
        m.num_demos = (int32_t)demo_ids.size();
        m.demo_ids = demo_ids.data();
        m.assignment = assignment.data();
        return &m;
    }
    std::vector<uint8_t> encode()
    {
        memtirl_learned_model_t *p = msg();
        std::vector<uint8_t> buf(memtirl_learned_model_t_encoded_size(p));
        EXPECT_EQ(memtirl_learned_model_t_encode(buf.data(), 0, (int)buf.size(), p), (int)buf.size());
        return buf;
    }
};

} // namespace

TEST(WorldFromMsg, CopiesAValidWorld)
{
    WorldMsg wm;
    wm.add(3, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(5, OM_ONION_HOME, OM_PRED_BLEMISHED);
    wm.m.held_onion = 5;
    wm.list = {3};
    ex_world_t w = wm.world();
    EXPECT_EQ(w.num_onions, 2);
    EXPECT_EQ(w.onions[1].id, 5);
    EXPECT_EQ(w.list_length, 1);
    EXPECT_EQ(w.blemished_list[0], 3);
    EXPECT_EQ(ex_world_find(&w, 5), 1);
    EXPECT_EQ(ex_world_find(&w, 9), -1);
    EXPECT_EQ(ex_world_find(&w, -1), -1);
}

TEST(WorldFromMsg, RejectsInconsistentWorlds)
{
    char err[200];
    ex_world_t w;
    {
        WorldMsg wm;
        wm.add(1, 7, OM_PRED_UNKNOWN);
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
        EXPECT_NE(std::string(err).find("location"), std::string::npos);
    }
    {
        WorldMsg wm;
        wm.add(1, OM_ONION_CONVEYOR, 3);
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
    {
        WorldMsg wm;
        wm.add(1, OM_ONION_CONVEYOR, 2);
        wm.add(1, OM_ONION_CONVEYOR, 2);
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
        EXPECT_NE(std::string(err).find("twice"), std::string::npos);
    }
    {
        WorldMsg wm;
        wm.add(1, OM_ONION_CONVEYOR, 2);
        wm.list = {4};
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
    {
        WorldMsg wm;
        wm.add(1, OM_ONION_CONVEYOR, 2);
        wm.m.held_onion = 1; // held but on the conveyor
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
    {
        WorldMsg wm;
        wm.m.gripper_location = 4;
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
    {
        WorldMsg wm;
        wm.m.list_status = -1;
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
    {
        WorldMsg wm;
        for (int i = 0; i < 65; ++i)
            wm.add(i, OM_ONION_CONVEYOR, 2);
        EXPECT_EQ(ex_world_from_msg(wm.msg(), &w, err, sizeof err), -1);
    }
}

TEST(MapState, TakesOnionFactorsFromTheFocusAndTheRestFromTheWorld)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(2, OM_ONION_IN_FRONT, OM_PRED_BLEMISHED);
    wm.add(3, OM_ONION_PLACED, OM_PRED_UNBLEMISHED);
    wm.m.gripper_location = OM_GRIPPER_IN_FRONT;
    wm.m.held_onion = 2;
    wm.m.list_status = OM_LIST_UNAVAILABLE;
    ex_world_t w = wm.world();
    int s = -1;
    ASSERT_EQ(map(w, F(2, -1, -1), nullptr, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_IN_FRONT, OM_PRED_BLEMISHED, OM_GRIPPER_IN_FRONT, OM_LIST_UNAVAILABLE));
    ASSERT_EQ(map(w, F(3, -1, -1), nullptr, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_PLACED, OM_PRED_UNBLEMISHED, OM_GRIPPER_IN_FRONT, OM_LIST_UNAVAILABLE));
    EXPECT_EQ(map(w, F(-1, -1, -1), nullptr, &s), EX_MAP_NO_FOCUS);
    EXPECT_EQ(map(w, F(9, -1, -1), nullptr, &s), EX_MAP_FOCUS_GONE);
}

TEST(MapState, HeldOnionWithGripperElsewhereIsInconsistent)
{
    WorldMsg wm;
    wm.add(2, OM_ONION_HOME, OM_PRED_UNKNOWN);
    wm.m.gripper_location = OM_GRIPPER_BIN;
    wm.m.held_onion = 2;
    ex_world_t w = wm.world();
    int s;
    EXPECT_EQ(map(w, F(2, -1, -1), nullptr, &s), EX_MAP_INCONSISTENT);
}

TEST(MapState, AnOnionThatLeftFromTheBinStaysInTheBin)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(8, EX_LOCATION_GONE, OM_PRED_BLEMISHED);
    wm.m.gripper_location = OM_GRIPPER_BIN;
    ex_world_t w = wm.world();
    int s;
    ASSERT_EQ(map(w, F(5, OM_ONION_IN_BIN, OM_PRED_BLEMISHED), nullptr, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_IN_BIN, OM_PRED_BLEMISHED, OM_GRIPPER_BIN, OM_LIST_UNAVAILABLE));
    // gone from the conveyor: vanished, the MDP cannot say where it is
    EXPECT_EQ(map(w, F(8, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED), nullptr, &s), EX_MAP_FOCUS_GONE);
    EXPECT_EQ(map(w, F(5, -1, -1), nullptr, &s), EX_MAP_FOCUS_GONE);
}

TEST(Targets, ClaimNewOnionPicksOnlyUnpredictedConveyorOnionsUniformly)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    wm.add(3, OM_ONION_PLACED, OM_PRED_UNKNOWN);
    wm.add(4, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(5, OM_ONION_IN_BIN, OM_PRED_UNKNOWN);
    wm.add(6, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    ex_world_t w = wm.world();
    om_rng_t rng;
    om_rng_seed(&rng, 3);
    int count[7] = {0};
    for (int i = 0; i < 3000; ++i) {
        int32_t id = ex_pick_new_onion(&w, nullptr, &rng);
        ASSERT_TRUE(id == 1 || id == 4 || id == 6) << id;
        count[id]++;
    }
    for (int id : {1, 4, 6})
        EXPECT_NEAR(count[id], 1000, 120) << id;
    // same seed, same choices
    om_rng_t a, b;
    om_rng_seed(&a, 99);
    om_rng_seed(&b, 99);
    for (int i = 0; i < 20; ++i)
        EXPECT_EQ(ex_pick_new_onion(&w, nullptr, &a), ex_pick_new_onion(&w, nullptr, &b));
}

TEST(Targets, NoCandidateGivesMinusOne)
{
    WorldMsg wm;
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    ex_world_t w = wm.world();
    om_rng_t rng;
    om_rng_seed(&rng, 1);
    EXPECT_EQ(ex_pick_new_onion(&w, nullptr, &rng), -1);
    EXPECT_EQ(ex_next_in_list(&w, -1), -1);
}

TEST(Targets, ClaimNextInListTakesTheFirstListedOnionStillOnTheBelt)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_IN_BIN, OM_PRED_BLEMISHED);
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    wm.add(3, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    wm.list = {1, 3, 2};
    wm.m.list_status = OM_LIST_NOT_EMPTY;
    ex_world_t w = wm.world();
    EXPECT_EQ(ex_next_in_list(&w, -1), 3);
    EXPECT_EQ(ex_next_in_list(&w, 3), 2); // the focus is not claimed again
}

TEST(Targets, CommandTargets)
{
    EXPECT_EQ(ex_command_target(OM_ACT_CLAIM_NEW_ONION, 4, 9), 9);
    EXPECT_EQ(ex_command_target(OM_ACT_CLAIM_NEXT_IN_LIST, 4, 9), 9);
    EXPECT_EQ(ex_command_target(OM_ACT_INSPECT_WITHOUT_PICKING, 4, 9), -1);
    EXPECT_EQ(ex_command_target(OM_ACT_PICK, 4, 9), 4);
    EXPECT_EQ(ex_command_target(OM_ACT_PLACE_IN_BIN, 4, -1), 4);
}

TEST(Model, AcceptsAValidModel)
{
    ModelMsg mm;
    ex_model_t m;
    char err[300];
    ASSERT_EQ(ex_model_from_msg(mm.msg(), &m, err, sizeof err), 0) << err;
    EXPECT_EQ(m.model_id, 42);
    EXPECT_EQ(m.num_behaviours, 2);
    EXPECT_STREQ(m.behaviours[1].name, "behaviour1");
    EXPECT_EQ(m.behaviours[1].policy[5], mm.policies[1][5]);
    EXPECT_STREQ(m.method, "test");
}

TEST(Model, EmptyNamesAreNamedByIndex)
{
    ModelMsg mm(1);
    mm.names[0] = "";
    ex_model_t m;
    char err[300];
    ASSERT_EQ(ex_model_from_msg(mm.msg(), &m, err, sizeof err), 0) << err;
    EXPECT_STREQ(m.behaviours[0].name, "behaviour-0");
}

TEST(Model, RejectsMalformedModelsWithAClearReason)
{
    struct Case {
        const char *what;
        void (*spoil)(ModelMsg &);
        const char *reason;
    };
    const Case cases[] = {
        {"wrong state count", [](ModelMsg &m) { m.policies[1].resize(100); }, "100 policy states"},
        {"NaN weight", [](ModelMsg &m) { m.weights[0][3] = NAN; }, "weight 3 is not finite"},
        {"Inf mixture", [](ModelMsg &) {}, nullptr},
        {"unknown action", [](ModelMsg &m) { m.policies[0][17] = 7; }, "policy[17] = 7"},
        {"negative action", [](ModelMsg &m) { m.policies[0][2] = -2; }, "policy[2] = -2"},
        {"too many features", [](ModelMsg &m) { m.weights[0].resize(65, 0.0); }, "num_features 65"},
        {"no behaviours", [](ModelMsg &m) { m.policies.clear(); m.weights.clear(); m.names.clear(); },
         "num_behaviours 0"},
        {"bad assignment", [](ModelMsg &m) { m.assignment[1] = 5; }, "assignment[1] = 5"},
    };
    for (const Case &c : cases) {
        if (!c.reason)
            continue;
        ModelMsg mm;
        c.spoil(mm);
        ex_model_t m;
        m.num_behaviours = -99;
        char err[300] = "";
        EXPECT_EQ(ex_model_from_msg(mm.msg(), &m, err, sizeof err), -1) << c.what;
        EXPECT_NE(std::string(err).find(c.reason), std::string::npos) << c.what << ": " << err;
        EXPECT_EQ(m.num_behaviours, -99) << "output touched on " << c.what;
    }
    {
        ModelMsg mm;
        memtirl_learned_model_t *p = mm.msg();
        p->behaviours[0].mixture_weight = INFINITY;
        ex_model_t m;
        char err[300];
        EXPECT_EQ(ex_model_from_msg(p, &m, err, sizeof err), -1);
    }
    {
        ModelMsg mm;
        mm.m.status = MEMTIRL_LEARNED_MODEL_T_STATUS_FAILED;
        mm.error = "diverged";
        ex_model_t m;
        char err[300];
        EXPECT_EQ(ex_model_from_msg(mm.msg(), &m, err, sizeof err), -1);
        EXPECT_NE(std::string(err).find("diverged"), std::string::npos);
    }
    {
        ModelMsg mm(17);
        ex_model_t m;
        char err[300];
        EXPECT_EQ(ex_model_from_msg(mm.msg(), &m, err, sizeof err), -1);
    }
}

TEST(ModelBytes, RoundTripAndEveryTruncationIsRejected)
{
    ModelMsg mm;
    std::vector<uint8_t> buf = mm.encode();
    ex_model_t m;
    char err[300];
    ASSERT_EQ(ex_model_from_bytes(buf.data(), buf.size(), &m, err, sizeof err), 0) << err;
    EXPECT_EQ(m.behaviours[0].policy[100], mm.policies[0][100]);
    for (size_t n = 0; n < buf.size(); n += 7)
        EXPECT_EQ(ex_model_from_bytes(buf.data(), n, &m, err, sizeof err), -1) << n;
    std::vector<uint8_t> longer = buf;
    longer.push_back(0);
    EXPECT_EQ(ex_model_from_bytes(longer.data(), longer.size(), &m, err, sizeof err), -1);
    std::vector<uint8_t> wrong = buf;
    wrong[0] ^= 0x5a;
    EXPECT_EQ(ex_model_from_bytes(wrong.data(), wrong.size(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("fingerprint"), std::string::npos);
    EXPECT_EQ(ex_model_from_bytes(nullptr, 0, &m, err, sizeof err), -1);
}

TEST(ModelBytes, ZeroStateBehaviourIsRejectedWithoutDecoding)
{
    // LCM's C decoder would memcpy(NULL, p, 0) for the empty policy (UBSan).
    ModelMsg mm(2);
    mm.policies[1].clear();
    std::vector<uint8_t> buf = mm.encode();
    ex_model_t m;
    char err[300];
    EXPECT_EQ(ex_model_from_bytes(buf.data(), buf.size(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("policy is empty"), std::string::npos) << err;
    memtirl_wire_reason_t reason = MEMTIRL_WIRE_SHORT;
    EXPECT_EQ(ex_wire_check(memtirl_wire_check_learned_model_t, buf.data(), buf.size(), &reason, err, sizeof err), -1);
    EXPECT_EQ(reason, MEMTIRL_WIRE_OK); // a valid encoding, refused only for the C decoder's sake
}

TEST(ModelBytes, HugeClaimedSizesAreRejectedBeforeDecoding)
{
    ModelMsg mm(1);
    std::vector<uint8_t> buf = mm.encode();
    // num_behaviours follows: hash, 4 int64, method, status, error, 4+8+8+1+8+8
    size_t pos = 8 + 32 + 4 + mm.method.size() + 1 + 1 + 4 + mm.error.size() + 1 + 37;
    ASSERT_EQ(buf[pos + 3], 1); // num_behaviours = 1, big endian
    std::vector<uint8_t> bad = buf;
    bad[pos] = 0x7f; // 2^31-ish behaviours
    ex_model_t m;
    char err[300];
    EXPECT_EQ(ex_model_from_bytes(bad.data(), bad.size(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("num_behaviours"), std::string::npos) << err;
    bad = buf;
    bad[pos + 3] = 20;
    EXPECT_EQ(ex_model_from_bytes(bad.data(), bad.size(), &m, err, sizeof err), -1);
    bad = buf;
    bad[pos] = 0xff; // negative count
    EXPECT_EQ(ex_model_from_bytes(bad.data(), bad.size(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("outside 0..16"), std::string::npos) << err;
}

TEST(ModelBytes, FlippedBytesNeverCrash)
{
    ModelMsg mm;
    std::vector<uint8_t> buf = mm.encode();
    om_rng_t rng;
    om_rng_seed(&rng, 5);
    int accepted = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<uint8_t> b = buf;
        int flips = 1 + (int)om_rng_below(&rng, 4);
        for (int k = 0; k < flips; ++k)
            b[om_rng_below(&rng, (uint32_t)b.size())] = (uint8_t)om_rng_below(&rng, 256);
        ex_model_t m;
        char err[300];
        if (ex_model_from_bytes(b.data(), b.size(), &m, err, sizeof err) == 0) {
            ++accepted;
            for (int i = 0; i < m.num_behaviours; ++i)
                for (int s = 0; s < OM_NUM_STATES; ++s)
                    ASSERT_TRUE(m.behaviours[i].policy[s] >= -1 && m.behaviours[i].policy[s] < 7);
        }
    }
    // flips inside weights or ids keep a valid model; most others do not
    EXPECT_GT(accepted, 0);
    EXPECT_LT(accepted, 2000);
}

TEST(ModelFile, LoadsAndReportsErrors)
{
    ModelMsg mm;
    std::vector<uint8_t> buf = mm.encode();
    std::string path = ::testing::TempDir() + "executor_model_test.bin";
    FILE *f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(buf.data(), 1, buf.size(), f);
    std::fclose(f);
    ex_model_t m;
    char err[300];
    EXPECT_EQ(ex_model_load_file(path.c_str(), &m, err, sizeof err), 0) << err;
    f = std::fopen(path.c_str(), "wb");
    std::fwrite(buf.data(), 1, buf.size() / 2, f);
    std::fclose(f);
    EXPECT_EQ(ex_model_load_file(path.c_str(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find(path), std::string::npos);
    std::remove(path.c_str());
    EXPECT_EQ(ex_model_load_file("/nonexistent/model.bin", &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("No such file"), std::string::npos) << err;
    // The one model-file limit (memtirl/msg_file.h): a valid model padded one
    // byte past the largest learned_model_t is refused by its size.
    buf.resize(387971 + 1, 0);
    f = std::fopen(path.c_str(), "wb");
    std::fwrite(buf.data(), 1, buf.size(), f);
    std::fclose(f);
    EXPECT_EQ(ex_model_load_file(path.c_str(), &m, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("387971 bytes"), std::string::npos) << err;
    std::remove(path.c_str());
}

TEST(WireChecks, WorldBatchAndResultEncodings)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    wm.list = {2};
    memtirl_world_state_t *w = wm.msg();
    std::vector<uint8_t> buf(memtirl_world_state_t_encoded_size(w));
    memtirl_world_state_t_encode(buf.data(), 0, (int)buf.size(), w);
    char err[200];
    EXPECT_EQ(ex_world_check_encoding(buf.data(), buf.size(), err, sizeof err), 0) << err;
    for (size_t n = 0; n < buf.size(); ++n)
        EXPECT_EQ(ex_world_check_encoding(buf.data(), n, err, sizeof err), -1);
    EXPECT_EQ(ex_batch_check_encoding(buf.data(), buf.size(), err, sizeof err), -1);

    int32_t ids[2] = {1, 2};
    int8_t blem[2] = {1, 0}, loc[2] = {2, 0}, pred[2] = {0, 1}, insp[2] = {1, 1};
    memtirl_batch_result_t b{};
    b.num_onions = 2;
    b.onion_id = ids;
    b.blemished = blem;
    b.final_location = loc;
    b.final_prediction = pred;
    b.was_inspected = insp;
    buf.assign(memtirl_batch_result_t_encoded_size(&b), 0);
    memtirl_batch_result_t_encode(buf.data(), 0, (int)buf.size(), &b);
    EXPECT_EQ(ex_batch_check_encoding(buf.data(), buf.size(), err, sizeof err), 0) << err;
    EXPECT_EQ(ex_batch_check_encoding(buf.data(), buf.size() - 1, err, sizeof err), -1);

    memtirl_arm_result_t r{};
    r.detail = const_cast<char *>("onion gone");
    buf.assign(memtirl_arm_result_t_encoded_size(&r), 0);
    memtirl_arm_result_t_encode(buf.data(), 0, (int)buf.size(), &r);
    EXPECT_EQ(ex_arm_result_check_encoding(buf.data(), buf.size(), err, sizeof err), 0) << err;
    // the string's terminating NUL is required
    buf[buf.size() - 9] = 'x';
    EXPECT_EQ(ex_arm_result_check_encoding(buf.data(), buf.size(), err, sizeof err), -1);
}

TEST(Policy, TakesTheTableOrAnAdmissibleReplacement)
{
    ex_behaviour_t b{};
    int s = om_start_state();
    b.policy[s] = OM_ACT_PICK;
    om_rng_t rng;
    om_rng_seed(&rng, 1);
    int replaced = -1;
    EXPECT_EQ(ex_policy_action(&b, s, &rng, &replaced), OM_ACT_PICK);
    EXPECT_EQ(replaced, 0);
    b.policy[s] = OM_ACT_PLACE_IN_BIN; // not admissible with the onion on the belt
    std::set<int> seen;
    for (int i = 0; i < 200; ++i) {
        int a = ex_policy_action(&b, s, &rng, &replaced);
        EXPECT_EQ(replaced, 1);
        EXPECT_TRUE(om_action_admissible(s, a));
        seen.insert(a);
    }
    EXPECT_EQ(seen.size(), 3u); // Pick, ClaimNewOnion, InspectWithoutPicking
    b.policy[s] = -1;
    EXPECT_TRUE(om_action_admissible(s, ex_policy_action(&b, s, &rng, &replaced)));
    EXPECT_EQ(replaced, 1);
    EXPECT_EQ(ex_policy_action(&b, OM_NUM_STATES, &rng, &replaced), -1);
}

TEST(Demo, RecordsOnlyTransitionsTheMdpAllows)
{
    ex_demo_t d;
    int s0 = om_start_state();
    ASSERT_EQ(ex_demo_start(&d, s0), 0);
    int s1 = state_of(OM_ONION_HOME, OM_PRED_UNKNOWN, OM_GRIPPER_HOME, OM_LIST_UNAVAILABLE);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_PICK, s1), 0);
    int s2 = state_of(OM_ONION_IN_FRONT, OM_PRED_BLEMISHED, OM_GRIPPER_IN_FRONT, OM_LIST_UNAVAILABLE);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_INSPECT_AFTER_PICKING, s2), 0);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_PLACE_IN_BIN, s2), 0); // failed action: no-op
    // a jump the MDP does not model
    int bad = state_of(OM_ONION_CONVEYOR, OM_PRED_UNBLEMISHED, OM_GRIPPER_CONVEYOR, OM_LIST_EMPTY);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_PLACE_IN_BIN, bad), -1);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_PICK, s2), -1); // not admissible when held in front
    EXPECT_EQ(d.n, 3);
    int32_t states[4], actions[3];
    for (int i = 0; i <= d.n; ++i)
        states[i] = d.states[i];
    for (int i = 0; i < d.n; ++i)
        actions[i] = d.actions[i];
    EXPECT_EQ(om_trajectory_check(states, actions, d.n), 0);
    EXPECT_EQ(ex_demo_start(&d, -1), -1);
}

TEST(Demo, StopsAtTheMaximumLength)
{
    ex_demo_t d;
    int s = om_start_state();
    ex_demo_start(&d, s);
    for (int i = 0; i < EX_MAX_STEPS; ++i)
        ASSERT_EQ(ex_demo_append(&d, OM_ACT_PICK, s), 0);
    EXPECT_EQ(ex_demo_append(&d, OM_ACT_PICK, s), -2);
}

TEST(Outcome, CountsFromBatchResults)
{
    // 4 blemished: 2 binned, 1 left, 1 still in the gripper; 4 good: 1 binned, 3 left
    int32_t ids[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    int8_t blem[8] = {1, 1, 1, 1, 0, 0, 0, 0};
    int8_t loc[8] = {2, 2, 0, 3, 2, 0, 4, 5};
    int8_t pred[8] = {0}, insp[8] = {0};
    memtirl_batch_result_t b{};
    b.num_onions = 8;
    b.onion_id = ids;
    b.blemished = blem;
    b.final_location = loc;
    b.final_prediction = pred;
    b.was_inspected = insp;
    ex_outcome_t o{};
    EXPECT_TRUE(std::isnan(ex_outcome_precision(&o)));
    EXPECT_TRUE(std::isnan(ex_outcome_recall(&o)));
    ASSERT_EQ(ex_outcome_add_batch(&o, &b), 0);
    ASSERT_EQ(ex_outcome_add_batch(&o, &b), 0);
    EXPECT_EQ(o.batches, 2);
    EXPECT_EQ(o.tp, 4);
    EXPECT_EQ(o.fp, 2);
    EXPECT_EQ(o.fn, 4);
    EXPECT_EQ(o.tn, 6);
    EXPECT_EQ(o.onions_seen, 16);
    EXPECT_EQ(o.onions_elsewhere, 2);
    EXPECT_NEAR(ex_outcome_precision(&o), 100.0 * 4 / 6, 1e-12);
    EXPECT_NEAR(ex_outcome_recall(&o), 50.0, 1e-12);
    loc[0] = 9;
    EXPECT_EQ(ex_outcome_add_batch(&o, &b), -1);
    EXPECT_EQ(o.batches, 2);
}

TEST(RollPredictions, AreForgottenWithTheirList)
{
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);   // judged by a roll
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_UNBLEMISHED); // judged by a roll
    wm.add(3, OM_ONION_PLACED, OM_PRED_UNBLEMISHED);   // inspected, placed back
    wm.add(4, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);   // inspected (e.g. dropped back)
    wm.m.list_status = OM_LIST_UNAVAILABLE;
    ex_world_t w = wm.world();
    ex_inspected_t in;
    ex_inspected_clear(&in);
    ex_inspected_add(&in, 3);
    ex_inspected_add(&in, 4);
    ex_inspected_add(&in, 4);
    EXPECT_EQ(in.count, 2);
    int s;
    ASSERT_EQ(map(w, F(1, -1, -1), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_CONVEYOR, OM_PRED_UNKNOWN, OM_GRIPPER_HOME, OM_LIST_UNAVAILABLE));
    ASSERT_EQ(map(w, F(4, -1, -1), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_CONVEYOR, OM_PRED_BLEMISHED, OM_GRIPPER_HOME, OM_LIST_UNAVAILABLE));
    om_rng_t rng;
    om_rng_seed(&rng, 2);
    for (int i = 0; i < 50; ++i) {
        int32_t id = ex_pick_new_onion(&w, &in, &rng);
        EXPECT_TRUE(id == 1 || id == 2) << id;
    }
    // while the list exists the roll's prediction is what the MDP sees
    wm.m.list_status = OM_LIST_NOT_EMPTY;
    wm.list = {1};
    w = wm.world();
    ASSERT_EQ(map(w, F(1, -1, -1, 1), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_CONVEYOR, OM_PRED_BLEMISHED, OM_GRIPPER_HOME, OM_LIST_NOT_EMPTY));
    // a roll reports only blemishes: one it found good is unknown to the MDP
    ASSERT_EQ(map(w, F(2), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_CONVEYOR, OM_PRED_UNKNOWN, OM_GRIPPER_HOME, OM_LIST_NOT_EMPTY));
    // ... which is the MDP's outcome of a roll that lists nothing
    wm.list.clear();
    wm.m.list_status = OM_LIST_EMPTY;
    w = wm.world();
    ASSERT_EQ(map(w, F(2), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_CONVEYOR, OM_PRED_UNKNOWN, OM_GRIPPER_HOME, OM_LIST_EMPTY));
    int before = state_of(OM_ONION_IN_BIN, OM_PRED_BLEMISHED, OM_GRIPPER_HOME, OM_LIST_UNAVAILABLE);
    EXPECT_GT(om_transition_prob(before, OM_ACT_INSPECT_WITHOUT_PICKING, s), 0.0);
    // a close inspection's verdict stays
    ASSERT_EQ(map(w, F(3), &in, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_PLACED, OM_PRED_UNBLEMISHED, OM_GRIPPER_HOME, OM_LIST_EMPTY));
}

TEST(RollPredictions, TheInspectedRingIsBounded)
{
    ex_inspected_t in;
    ex_inspected_clear(&in);
    for (int32_t id = 0; id < 3 * EX_MAX_INSPECTED; ++id)
        ex_inspected_add(&in, id);
    EXPECT_EQ(in.count, EX_MAX_INSPECTED);
    EXPECT_TRUE(ex_inspected_has(&in, 3 * EX_MAX_INSPECTED - 1));
    EXPECT_FALSE(ex_inspected_has(&in, 0));
}

TEST(ListStatus, TheFocusFromTheListKeepsItNotEmptyUntilBinned)
{
    // after a roll listing only onion 1, which the MDP puts in focus
    WorldMsg wm;
    wm.add(1, OM_ONION_CONVEYOR, OM_PRED_BLEMISHED);
    wm.add(2, OM_ONION_CONVEYOR, OM_PRED_UNBLEMISHED);
    wm.m.list_status = OM_LIST_NOT_EMPTY;
    wm.list = {1};
    ex_world_t w = wm.world();
    ex_focus_t f = F(1, -1, -1, 1);
    EXPECT_EQ(ex_list_status(&w, &f), OM_LIST_NOT_EMPTY);
    // picked: the simulator may drop it from its list and call the list empty
    wm.onions[0].location = OM_ONION_HOME;
    wm.m.held_onion = 1;
    wm.m.gripper_location = OM_GRIPPER_HOME;
    wm.list.clear();
    wm.m.list_status = OM_LIST_EMPTY;
    w = wm.world();
    EXPECT_EQ(ex_list_status(&w, &f), OM_LIST_NOT_EMPTY);
    int s;
    ASSERT_EQ(ex_map_state(&w, &f, nullptr, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_HOME, OM_PRED_BLEMISHED, OM_GRIPPER_HOME, OM_LIST_NOT_EMPTY));
    // binned: nothing else listed, so empty
    wm.onions[0].location = OM_ONION_IN_BIN;
    wm.m.held_onion = -1;
    wm.m.gripper_location = OM_GRIPPER_BIN;
    w = wm.world();
    EXPECT_EQ(ex_list_status(&w, &f), OM_LIST_EMPTY);
    // a focus not from the list does not count; other listed onions do
    ex_focus_t g = F(2);
    wm.onions[0].location = OM_ONION_CONVEYOR;
    wm.list = {1};
    w = wm.world();
    EXPECT_EQ(ex_list_status(&w, &g), OM_LIST_NOT_EMPTY);
    wm.list.clear();
    w = wm.world();
    EXPECT_EQ(ex_list_status(&w, &g), OM_LIST_EMPTY);
    wm.m.list_status = OM_LIST_UNAVAILABLE;
    w = wm.world();
    EXPECT_EQ(ex_list_status(&w, &f), OM_LIST_UNAVAILABLE);
}

TEST(Focus, UpdateRemembersTheLastSighting)
{
    WorldMsg wm;
    wm.add(4, OM_ONION_IN_BIN, OM_PRED_BLEMISHED);
    ex_world_t w = wm.world();
    ex_focus_t f = F(4);
    ex_focus_update(&f, &w);
    EXPECT_EQ(f.last_location, OM_ONION_IN_BIN);
    EXPECT_EQ(f.last_prediction, OM_PRED_BLEMISHED);
    WorldMsg next; // the batch ended: onion 4 is gone
    next.add(9, OM_ONION_CONVEYOR, OM_PRED_UNKNOWN);
    next.m.gripper_location = OM_GRIPPER_BIN;
    w = next.world();
    ex_focus_update(&f, &w);
    EXPECT_EQ(f.last_location, OM_ONION_IN_BIN);
    int s;
    ASSERT_EQ(ex_map_state(&w, &f, nullptr, &s), EX_MAP_OK);
    EXPECT_EQ(s, state_of(OM_ONION_IN_BIN, OM_PRED_BLEMISHED, OM_GRIPPER_BIN, OM_LIST_UNAVAILABLE));
}
