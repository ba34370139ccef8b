// Model files: round trip through the C++ and the C decoders, expert policies.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>

#include "memtirl/learner/model_file.hpp"
#include "memtirl/msg_file.h"
#include "memtirl/learner/tabular_mdp.hpp"
#include "test_util.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
#include "memtirl_learned_model_t.h"
}

using namespace memtirl::learner;

TEST(ModelFile, ExpertModelRoundTripsAndDecodesInC)
{
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    ASSERT_TRUE(m);
    Expected<std::vector<Behaviour>> bs = load_behaviours(std::string(MEMTIRL_SOURCE_DIR) + "/config/experts.ini");
    ASSERT_TRUE(bs) << bs.error();
    Expected<memtirl::learned_model_t> model = expert_model(*m, *bs);
    ASSERT_TRUE(model) << model.error();
    ASSERT_EQ(model->num_behaviours, 2);
    const std::string path = ::testing::TempDir() + "/experts.model";
    ASSERT_TRUE(write_model_file(path, *model).is_ok());

    Expected<memtirl::learned_model_t> back = read_model_file(path);
    ASSERT_TRUE(back) << back.error();
    EXPECT_EQ(back->behaviours[0].name, "pick-inspect-place");
    EXPECT_EQ(back->behaviours[1].name, "roll-pick-place");

    // The executor's path: plain C decoding of the file's bytes.
    std::ifstream in(path, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    memtirl_learned_model_t c;
    ASSERT_EQ(memtirl_learned_model_t_decode(bytes.data(), 0, (int)bytes.size(), &c), (int)bytes.size());
    ASSERT_EQ(c.num_behaviours, 2);
    for (int b = 0; b < 2; ++b) {
        ASSERT_EQ(c.behaviours[b].num_states, OM_NUM_STATES);
        for (int s = 0; s < OM_NUM_STATES; ++s) {
            int a = c.behaviours[b].policy[s];
            EXPECT_EQ(a, model->behaviours[b].policy[s]);
            EXPECT_TRUE(a >= 0 && om_action_admissible(s, a)) << "state " << s;
        }
    }
    // From the single start (onion on the conveyor, unknown, home, no list)
    // pick-inspect-place picks and roll-pick-place rolls.
    EXPECT_EQ(c.behaviours[0].policy[om_start_state()], OM_ACT_PICK);
    EXPECT_EQ(c.behaviours[1].policy[om_start_state()], OM_ACT_INSPECT_WITHOUT_PICKING);
    memtirl_learned_model_t_decode_cleanup(&c);
    std::remove(path.c_str());
}

TEST(ModelFile, RejectsGarbageAndBadModels)
{
    const std::string path = ::testing::TempDir() + "/garbage.model";
    {
        std::ofstream out(path, std::ios::binary);
        out << "this is not an LCM message";
    }
    Expected<memtirl::learned_model_t> r = read_model_file(path);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("learned_model_t"), std::string::npos) << r.error();
    std::remove(path.c_str());
    EXPECT_EQ(read_model_file(path + ".missing").status().code(), ErrorCode::kIo);
    // One byte past the one model-file limit (memtirl/msg_file.h), refused by size.
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out << std::string(MEMTIRL_MODEL_FILE_MAX_BYTES + 1, '\0');
    }
    r = read_model_file(path);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().find("387971 bytes"), std::string::npos) << r.error();
    std::remove(path.c_str());

    memtirl::learned_model_t bad{};
    bad.num_behaviours = 1; // but no behaviour in the vector
    EXPECT_FALSE(write_model_file(path, bad).is_ok());
    EXPECT_FALSE(load_behaviours("/nonexistent/experts.ini"));
}

// Found by tests/fuzz/fuzz_model_file: read_model_file handed the bytes to
// LCM's C++ decoder unchecked, so a string length of 0 aborted the process
// (std::length_error) and 0x80000000 read 2 GiB past the buffer; a NUL inside
// a string was accepted and the model could then not be written back.
TEST(ModelFile, HostileStringLengthsAreRefusedBeforeDecoding)
{
    memtirl::learned_model_t m{};
    m.method = "memtirl";
    m.num_behaviours = 1;
    m.behaviours.resize(1);
    m.behaviours[0].name = "b";
    m.behaviours[0].num_states = 2;
    m.behaviours[0].policy = {0, -1};
    m.behaviours[0].mixture_weight = 1.0;
    std::vector<uint8_t> good(size_t(m.getEncodedSize()));
    ASSERT_EQ(m.encode(good.data(), 0, int(good.size())), int(good.size()));
    ASSERT_TRUE(check_model_encoding(good.data(), good.size()).is_ok());
    const std::string path = ::testing::TempDir() + "/hostile.model";
    auto write = [&](const std::vector<uint8_t> &b) {
        std::ofstream(path, std::ios::binary | std::ios::trunc)
            .write(reinterpret_cast<const char *>(b.data()), std::streamsize(b.size()));
    };
    write(good);
    ASSERT_TRUE(read_model_file(path)) << read_model_file(path).error();
    for (uint32_t bad : {0x80000000u, 0u, 0xFFFFFFFFu, 0x7FFFFFFFu, 9u}) {
        auto b = good;
        // method's int32 length follows the fingerprint and four int64s.
        for (int i = 0; i < 4; ++i) b[40 + size_t(i)] = uint8_t(bad >> (24 - 8 * i));
        write(b);
        Expected<memtirl::learned_model_t> r = read_model_file(path);
        ASSERT_FALSE(r) << "length " << bad;
        EXPECT_NE(r.error().find("learned_model_t"), std::string::npos) << r.error();
    }
    auto b = good;
    b[44 + 2] = 0; // "me\0tirl"
    write(b);
    EXPECT_FALSE(read_model_file(path));
    b = good;
    b.push_back(0);
    EXPECT_FALSE(check_model_encoding(b.data(), b.size()).is_ok());
    b = good;
    b.pop_back();
    EXPECT_FALSE(check_model_encoding(b.data(), b.size()).is_ok());
    EXPECT_FALSE(check_model_encoding(nullptr, 0).is_ok());
}
