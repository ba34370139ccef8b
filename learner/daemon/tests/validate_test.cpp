#include <gtest/gtest.h>

#include "memtirl/daemon/validate.hpp"
#include "memtirl/demonstration_label_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "test_util.hpp"

using namespace memtirl::daemon;
using memtirl::daemon::test::encode;
using memtirl::daemon::test::random_demo;

namespace {

Reject check(const memtirl::demonstration_t &m, Demo *out = nullptr)
{
    auto buf = encode(m);
    std::string why;
    return parse_demonstration(buf.data(), buf.size(), out, &why);
}

} // namespace

TEST(Validate, AcceptsAValidDemonstrationAndCopiesIt)
{
    auto m = random_demo(42, 50, 7);
    Demo d;
    ASSERT_EQ(check(m, &d), Reject::kNone);
    EXPECT_EQ(d.id, 42);
    ASSERT_EQ(d.actions.size(), 50u);
    ASSERT_EQ(d.states.size(), 51u);
    for (int t = 0; t < 50; ++t) EXPECT_EQ(d.actions[size_t(t)], m.actions[size_t(t)]);
    for (int t = 0; t <= 50; ++t) EXPECT_EQ(d.states[size_t(t)], m.states[size_t(t)]);
}

TEST(Validate, LongestValidDemonstrationFitsTheSizeLimit)
{
    auto m = random_demo(1, memtirl::demonstration_t::MAX_STEPS, 3);
    auto buf = encode(m);
    EXPECT_EQ(buf.size(), max_demonstration_bytes());
    EXPECT_EQ(check(m), Reject::kNone);
}

TEST(Validate, RejectsEachKindOfBadDemonstration)
{
    auto base = random_demo(5, 20, 11);

    auto m = base;
    m.mdp_num_states = 125;
    EXPECT_EQ(check(m), Reject::kRange);

    m = base;
    m.states[3] = OM_NUM_STATES;
    EXPECT_EQ(check(m), Reject::kRange);

    m = base;
    m.states[0] = -1;
    EXPECT_EQ(check(m), Reject::kRange);

    m = base;
    m.actions[4] = OM_NUM_ACTIONS;
    EXPECT_EQ(check(m), Reject::kRange);

    // From the single start (onion on the conveyor, no list) PlaceInBin is inadmissible.
    m = base;
    m.actions[0] = OM_ACT_PLACE_IN_BIN;
    EXPECT_EQ(check(m), Reject::kInadmissible);

    // An admissible action with a next state it cannot reach.
    m = base;
    ASSERT_EQ(m.states[0], om_start_state());
    m.actions[0] = OM_ACT_PICK;
    int unreachable = -1;
    for (int s = 0; s < OM_NUM_STATES && unreachable < 0; ++s)
        if (om_transition_prob(m.states[0], OM_ACT_PICK, s) == 0.0) unreachable = s;
    ASSERT_GE(unreachable, 0);
    m.states[1] = int16_t(unreachable);
    EXPECT_EQ(check(m), Reject::kInadmissible);

    m = base;
    m.num_states = m.num_actions; // inconsistent lengths
    m.states.pop_back();
    EXPECT_EQ(check(m), Reject::kLength);

    m = base;
    m.num_actions = 0;
    m.actions.clear();
    m.num_states = 1;
    m.states.resize(1);
    EXPECT_EQ(check(m), Reject::kLength);
}

TEST(Validate, RejectsOversizeAndUndecodableBuffers)
{
    auto m = random_demo(9, memtirl::demonstration_t::MAX_STEPS + 1, 1);
    EXPECT_EQ(check(m), Reject::kSize);

    auto buf = encode(random_demo(9, 10, 1));
    std::string why;
    // Truncated by one byte, by half, and to nothing.
    EXPECT_EQ(parse_demonstration(buf.data(), buf.size() - 1, nullptr, &why), Reject::kDecode);
    EXPECT_EQ(parse_demonstration(buf.data(), buf.size() / 2, nullptr, &why), Reject::kDecode);
    EXPECT_EQ(parse_demonstration(buf.data(), 0, nullptr, &why), Reject::kDecode);
    // Trailing garbage.
    auto longer = buf;
    longer.push_back(0);
    EXPECT_EQ(parse_demonstration(longer.data(), longer.size(), nullptr, &why), Reject::kDecode);
    // Wrong fingerprint.
    auto wrong = buf;
    wrong[0] ^= 0xFF;
    EXPECT_EQ(parse_demonstration(wrong.data(), wrong.size(), nullptr, &why), Reject::kDecode);
    EXPECT_FALSE(why.empty());
    // A hostile length field must not make the parser read or allocate past the buffer.
    auto hostile = buf;
    hostile[36] = 0x7F;
    memtirl_wire_reason_t wire = MEMTIRL_WIRE_OK;
    EXPECT_EQ(parse_demonstration(hostile.data(), hostile.size(), nullptr, &why, &wire), Reject::kSize);
    EXPECT_EQ(wire, MEMTIRL_WIRE_SIZE_FIELD);
    EXPECT_NE(why.find("demonstration_t.num_actions"), std::string::npos) << why;
}

TEST(Validate, RandomBytesNeverPass)
{
    om_rng_t rng;
    om_rng_seed(&rng, 99);
    std::vector<uint8_t> buf;
    for (int i = 0; i < 2000; ++i) {
        buf.resize(om_rng_below(&rng, 4000));
        for (auto &b : buf) b = uint8_t(om_rng_next(&rng));
        std::string why;
        EXPECT_NE(parse_demonstration(buf.data(), buf.size(), nullptr, &why), Reject::kNone);
    }
}

namespace {
std::vector<uint8_t> encode_request(const memtirl::learn_request_t &r)
{
    std::vector<uint8_t> buf(size_t(r.getEncodedSize()));
    r.encode(buf.data(), 0, int(buf.size()));
    return buf;
}
memtirl::learn_request_t good_request()
{
    memtirl::learn_request_t r;
    r.utime = 1;
    r.seq = 1;
    r.request_id = 77;
    r.method = "memtirl";
    r.if_busy = memtirl::learn_request_t::IF_BUSY_QUEUE;
    r.seed = 3;
    r.max_clusters = 6;
    r.max_iterations = 0;
    r.incremental = memtirl::learn_request_t::INCREMENTAL_KEEP;
    r.incremental_every = 0;
    r.incremental_seconds = 0;
    return r;
}
Reject check_request(const memtirl::learn_request_t &r, Request *out = nullptr)
{
    auto buf = encode_request(r);
    std::string why;
    return parse_request(buf.data(), buf.size(), out, &why);
}
} // namespace

TEST(Validate, Requests)
{
    Request q;
    ASSERT_EQ(check_request(good_request(), &q), Reject::kNone);
    EXPECT_EQ(q.request_id, 77);
    EXPECT_EQ(q.method, "memtirl");
    EXPECT_EQ(q.max_clusters, 6);

    auto r = good_request();
    r.method = "";
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r.method = "mem tirl";
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r = good_request();
    r.if_busy = 5;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r = good_request();
    r.max_clusters = -1;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r.max_clusters = 17;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r = good_request();
    r.max_iterations = -3;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r = good_request();
    r.incremental = 3;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r.incremental = memtirl::learn_request_t::INCREMENTAL_ON;
    r.incremental_every = -1;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r.incremental_every = 16;
    r.incremental_seconds = kMaxIncrementalSeconds + 1;
    EXPECT_EQ(check_request(r), Reject::kRequest);
    r.incremental_seconds = 30;
    ASSERT_EQ(check_request(r, &q), Reject::kNone);
    EXPECT_EQ(int(q.incremental), int(memtirl::learn_request_t::INCREMENTAL_ON));
    EXPECT_EQ(q.incremental_every, 16);
    EXPECT_EQ(q.incremental_seconds, 30);
    r = good_request();
    r.method = std::string(600, 'a');
    EXPECT_EQ(check_request(r), Reject::kSize);
    r.method = std::string(kMaxMethodName + 1, 'a'); // `memtirl learn --method <33 chars>`
    EXPECT_EQ(check_request(r), Reject::kDecode);
    r.method = std::string(kMaxMethodName, 'a');
    EXPECT_EQ(check_request(r), Reject::kNone);

    auto buf = encode_request(good_request());
    std::string why;
    EXPECT_EQ(parse_request(buf.data(), buf.size() - 2, nullptr, &why), Reject::kDecode);
    // A negative string length must be caught, not crash.
    auto bad = buf;
    // fingerprint 8 + utime 8 + seq 8 + request_id 8 = 32: the string length.
    bad[32] = 0xFF;
    bad[33] = 0xFF;
    bad[34] = 0xFF;
    bad[35] = 0xF0;
    EXPECT_EQ(parse_request(bad.data(), bad.size(), nullptr, &why), Reject::kDecode);
    int64_t id = 0;
    ASSERT_TRUE(peek_request_id(bad.data(), bad.size(), &id));
    EXPECT_EQ(id, 77);
    EXPECT_FALSE(peek_request_id(bad.data(), 31, &id));
    // The 36-byte datagram that crashed the daemon: method length 0x80000000.
    std::vector<uint8_t> crash(buf.begin(), buf.begin() + 36);
    crash[32] = 0x80;
    crash[33] = crash[34] = crash[35] = 0;
    memtirl_wire_reason_t wire = MEMTIRL_WIRE_OK;
    EXPECT_EQ(parse_request(crash.data(), crash.size(), nullptr, &why, &wire), Reject::kDecode);
    EXPECT_EQ(wire, MEMTIRL_WIRE_STRING);
}

TEST(Validate, Labels)
{
    memtirl::demonstration_label_t l;
    l.utime = 1;
    l.seq = 2;
    l.demo_id = 33;
    l.behaviour = 1;
    l.behaviour_name = "roll";
    std::vector<uint8_t> buf(size_t(l.getEncodedSize()));
    l.encode(buf.data(), 0, int(buf.size()));
    Label out;
    std::string why;
    ASSERT_EQ(parse_label(buf.data(), buf.size(), &out, &why), Reject::kNone);
    EXPECT_EQ(out.demo_id, 33);
    EXPECT_EQ(out.behaviour, 1);
    // behaviour_name's length (after fingerprint, utime, seq, demo_id, behaviour) set to 0x80000000.
    auto bad = buf;
    bad[36] = 0x80;
    bad[37] = bad[38] = bad[39] = 0;
    memtirl_wire_reason_t wire = MEMTIRL_WIRE_OK;
    EXPECT_EQ(parse_label(bad.data(), bad.size(), &out, &why, &wire), Reject::kDecode);
    EXPECT_EQ(wire, MEMTIRL_WIRE_STRING);
    buf.push_back(1);
    EXPECT_EQ(parse_label(buf.data(), buf.size(), &out, &why, &wire), Reject::kDecode);
    EXPECT_EQ(wire, MEMTIRL_WIRE_TRAILING);
}

// Found by tests/fuzz/fuzz_msg_learn_request: LCM's C++ decoder computes
// length - 1 on the method string's length field, so 0x80000000 overflowed
// (and read 2 GiB past the buffer) and 0 threw; a NUL inside the string made
// C and C++ readers disagree. Each is refused as a decode error first.
TEST(Validate, RequestWithAHostileStringLengthIsRefusedBeforeDecoding)
{
    memtirl::learn_request_t q{};
    q.request_id = 3;
    q.method = "memtirl";
    std::vector<uint8_t> good(size_t(q.getEncodedSize()));
    q.encode(good.data(), 0, int(good.size()));
    Request out;
    std::string why;
    ASSERT_EQ(parse_request(good.data(), good.size(), &out, &why), Reject::kNone) << why;
    for (uint32_t bad : {0x80000000u, 0u, 0xFFFFFFFFu, 7u, 9u, 0x7FFFFFFFu}) {
        auto b = good;
        for (int i = 0; i < 4; ++i) b[32 + size_t(i)] = uint8_t(bad >> (24 - 8 * i));
        why.clear();
        EXPECT_EQ(parse_request(b.data(), b.size(), &out, &why), Reject::kDecode) << "length " << bad;
        EXPECT_FALSE(why.empty());
    }
    auto b = good;
    b[36 + 3] = 0; // "mem\0irl"
    EXPECT_EQ(parse_request(b.data(), b.size(), &out, &why), Reject::kDecode);
    auto shorter = good;
    shorter.pop_back();
    EXPECT_EQ(parse_request(shorter.data(), shorter.size(), &out, &why), Reject::kDecode);
}
