// Unit tests of the generated wire checks (memtirl/wire_check.h).
//
// Samples come from the generator's own random encoder, so every one is first
// proven a real LCM encoding: lcm-gen's C decoder must read it and its encoder
// must write back the same bytes. Then every mutation class must be refused
// with its reason.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "memtirl/wire_check.h"

#include "memtirl/arm_command_t.hpp"
#include "memtirl/arm_result_t.hpp"
#include "memtirl/batch_result_t.hpp"
#include "memtirl/demonstration_label_t.hpp"
#include "memtirl/demonstration_t.hpp"
#include "memtirl/executor_status_t.hpp"
#include "memtirl/ground_truth_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_behaviour_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/onion_t.hpp"
#include "memtirl/relay_status_t.hpp"
#include "memtirl/sim_control_t.hpp"
#include "memtirl/sim_status_t.hpp"
#include "memtirl/sort_outcome_t.hpp"
#include "memtirl/workspace_octomap_t.hpp"
#include "memtirl/world_state_t.hpp"

#include "memtirl_arm_command_t.h"
#include "memtirl_arm_result_t.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_demonstration_label_t.h"
#include "memtirl_demonstration_t.h"
#include "memtirl_executor_status_t.h"
#include "memtirl_ground_truth_t.h"
#include "memtirl_learn_request_t.h"
#include "memtirl_learned_behaviour_t.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_learner_status_t.h"
#include "memtirl_onion_t.h"
#include "memtirl_relay_status_t.h"
#include "memtirl_sim_control_t.h"
#include "memtirl_sim_status_t.h"
#include "memtirl_sort_outcome_t.h"
#include "memtirl_workspace_octomap_t.h"
#include "memtirl_world_state_t.h"

namespace {

/** What lcm-gen's C and C++ bindings say about one encoding. */
struct Binding {
    const char *name;
    int64_t (*hash)(void);
    /** Decodes, re-encodes into out; returns the decoder's byte count or -1. */
    int (*round_trip_c)(const uint8_t *buf, size_t len, std::vector<uint8_t> *out);
    int (*round_trip_cpp)(const uint8_t *buf, size_t len, std::vector<uint8_t> *out);
};

#define MW_BINDING(t)                                                                        \
    int round_trip_c_##t(const uint8_t *buf, size_t len, std::vector<uint8_t> *out)          \
    {                                                                                        \
        memtirl_##t m;                                                                       \
        std::memset(&m, 0, sizeof m);                                                        \
        int used = memtirl_##t##_decode(buf, 0, static_cast<int>(len), &m);                  \
        if (used < 0) return -1;                                                             \
        out->assign(static_cast<size_t>(memtirl_##t##_encoded_size(&m)), 0);                 \
        memtirl_##t##_encode(out->data(), 0, static_cast<int>(out->size()), &m);             \
        memtirl_##t##_decode_cleanup(&m);                                                    \
        return used;                                                                         \
    }                                                                                        \
    int round_trip_cpp_##t(const uint8_t *buf, size_t len, std::vector<uint8_t> *out)        \
    {                                                                                        \
        memtirl::t m;                                                                        \
        int used = m.decode(buf, 0, static_cast<int>(len));                                  \
        if (used < 0) return -1;                                                             \
        out->assign(static_cast<size_t>(m.getEncodedSize()), 0);                             \
        m.encode(out->data(), 0, static_cast<int>(out->size()));                             \
        return used;                                                                         \
    }
MEMTIRL_WIRE_FOR_EACH_TYPE(MW_BINDING)
#undef MW_BINDING

const std::vector<Binding> &bindings()
{
#define MW_ROW(t) {#t, __memtirl_##t##_get_hash, round_trip_c_##t, round_trip_cpp_##t},
    static const std::vector<Binding> rows = {MEMTIRL_WIRE_FOR_EACH_TYPE(MW_ROW)};
#undef MW_ROW
    return rows;
}

const memtirl_wire_type_t &type_of(const char *name)
{
    const memtirl_wire_type_t *t = memtirl_wire_type_by_name(name);
    if (!t) throw std::runtime_error(std::string("no wire type ") + name);
    return *t;
}

std::vector<uint8_t> sample(const memtirl_wire_type_t &t, uint64_t seed)
{
    std::vector<uint8_t> buf(t.max_size);
    size_t n = t.sample(buf.data(), buf.size(), seed);
    buf.resize(n);
    return buf;
}

struct Field {
    memtirl_wire_field_kind_t kind;
    size_t offset;
    int bytes;
    long long max;
};

void collect(void *ctx, memtirl_wire_field_kind_t kind, size_t offset, int bytes, long long max)
{
    static_cast<std::vector<Field> *>(ctx)->push_back({kind, offset, bytes, max});
}

void put_be(std::vector<uint8_t> *buf, size_t at, int bytes, int64_t v)
{
    for (int i = 0; i < bytes; ++i)
        (*buf)[at + size_t(i)] = uint8_t(uint64_t(v) >> (8 * (bytes - 1 - i)));
}

constexpr int kSeeds = 24;

} // namespace

TEST(WireCheck, EveryTypeIsInTheTable)
{
    EXPECT_EQ(memtirl_wire_num_types, bindings().size());
    for (const auto &b : bindings()) EXPECT_NE(memtirl_wire_type_by_name(b.name), nullptr) << b.name;
    EXPECT_NE(memtirl_wire_type_by_name("memtirl.learn_request_t"), nullptr);
    EXPECT_EQ(memtirl_wire_type_by_name("memtirl.no_such_t"), nullptr);
}

TEST(WireCheck, FingerprintsAgreeWithLcmGen)
{
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        EXPECT_EQ(t.fingerprint, b.hash()) << b.name;
        EXPECT_EQ(memtirl_wire_type_by_fingerprint(t.fingerprint), &t) << b.name;
    }
}

TEST(WireCheck, SamplesAreRealEncodingsAndPass)
{
    int empty_seen = 0, c_checked = 0;
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        for (uint64_t seed = 0; seed < kSeeds; ++seed) {
            auto buf = sample(t, seed);
            ASSERT_GT(buf.size(), 0u) << b.name;
            ASSERT_LE(buf.size(), t.max_size) << b.name;
            memtirl_wire_error_t err;
            EXPECT_EQ(t.check(buf.data(), buf.size(), &err), MEMTIRL_WIRE_OK) << b.name << ": " << err.message;
            EXPECT_EQ(err.message[0], 0);
            std::vector<uint8_t> again;
            ASSERT_EQ(b.round_trip_cpp(buf.data(), buf.size(), &again), int(buf.size())) << b.name << " seed " << seed;
            ASSERT_EQ(again, buf) << b.name << " seed " << seed << ": lcm-gen's C++ re-encodes it differently";
            // LCM 1.3.1's C decoder copies an empty int8 array with memcpy(NULL, p, 0):
            // the check reports it, and the C round trip is only run without one.
            if (err.empty_byte_array) {
                ++empty_seen;
                continue;
            }
            ASSERT_EQ(b.round_trip_c(buf.data(), buf.size(), &again), int(buf.size())) << b.name << " seed " << seed;
            ASSERT_EQ(again, buf) << b.name << " seed " << seed << ": lcm-gen's C re-encodes it differently";
            ++c_checked;
        }
    }
    EXPECT_GT(empty_seen, 0) << "no sample had an empty int8 array";
    EXPECT_GT(c_checked, 100);
}


TEST(WireCheck, ZeroValuedMessagesPass)
{
    // What a publisher sends with every array empty and every string "".
    memtirl_learned_model_t m;
    std::memset(&m, 0, sizeof m);
    m.method = const_cast<char *>("");
    m.error = const_cast<char *>("");
    std::vector<uint8_t> buf(size_t(memtirl_learned_model_t_encoded_size(&m)));
    ASSERT_GT(memtirl_learned_model_t_encode(buf.data(), 0, int(buf.size()), &m), 0);
    EXPECT_EQ(memtirl_wire_check_learned_model_t(buf.data(), buf.size(), nullptr), MEMTIRL_WIRE_OK);
}

TEST(WireCheck, TruncationAtEveryByteIsShort)
{
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        for (uint64_t seed = 0; seed < 6; ++seed) {
            auto buf = sample(t, seed);
            // Every prefix of small samples; of large ones a stride plus the tail.
            const size_t step = buf.size() <= 16384 ? 1 : 97;
            for (size_t n = 0; n < buf.size(); n += (n + 64 >= buf.size() ? 1 : step)) {
                std::vector<uint8_t> cut(buf.begin(), buf.begin() + long(n));
                memtirl_wire_error_t err;
                ASSERT_EQ(t.check(cut.data(), n, &err), MEMTIRL_WIRE_SHORT) << b.name << " cut at " << n;
                ASSERT_EQ(err.reason, MEMTIRL_WIRE_SHORT);
                ASSERT_LE(err.offset, n);
            }
        }
    }
    EXPECT_EQ(memtirl_wire_check_onion_t(nullptr, 100, nullptr), MEMTIRL_WIRE_SHORT);
}

TEST(WireCheck, FlippedFingerprintIsRefused)
{
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        auto buf = sample(t, 1);
        for (int bit = 0; bit < 64; ++bit) {
            auto bad = buf;
            bad[size_t(bit / 8)] ^= uint8_t(1u << (bit % 8));
            EXPECT_EQ(t.check(bad.data(), bad.size(), nullptr), MEMTIRL_WIRE_FINGERPRINT) << b.name << " bit " << bit;
        }
    }
}

TEST(WireCheck, TrailingByteIsRefused)
{
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        for (uint64_t seed = 0; seed < kSeeds; ++seed) {
            auto buf = sample(t, seed);
            buf.push_back(0);
            memtirl_wire_error_t err;
            auto r = t.check(buf.data(), buf.size(), &err);
            EXPECT_EQ(r, MEMTIRL_WIRE_TRAILING) << b.name << ": " << err.message;
            EXPECT_EQ(err.offset, buf.size() - 1);
        }
    }
}

TEST(WireCheck, EveryLengthFieldOutOfRangeIsRefused)
{
    size_t fields_seen = 0;
    for (const auto &b : bindings()) {
        const auto &t = type_of(b.name);
        for (uint64_t seed = 0; seed < 8; ++seed) {
            auto buf = sample(t, seed);
            std::vector<Field> fields;
            ASSERT_EQ(t.walk(buf.data(), buf.size(), nullptr, collect, &fields), MEMTIRL_WIRE_OK);
            for (const auto &f : fields) {
                ++fields_seen;
                std::vector<int64_t> bad = {-1, 0x7fffffff, int64_t(int32_t(0x80000000u)), f.max + 1};
                if (f.kind == MEMTIRL_WIRE_FIELD_STRING) {
                    bad.push_back(0);
                    bad.push_back(f.max + 2);
                }
                const auto want = f.kind == MEMTIRL_WIRE_FIELD_SIZE ? MEMTIRL_WIRE_SIZE_FIELD : MEMTIRL_WIRE_STRING;
                for (int64_t v : bad) {
                    if (f.kind == MEMTIRL_WIRE_FIELD_STRING && v == f.max + 1) continue; // max chars + NUL is valid
                    auto mutated = buf;
                    put_be(&mutated, f.offset, f.bytes, v);
                    memtirl_wire_error_t err;
                    ASSERT_EQ(t.check(mutated.data(), mutated.size(), &err), want)
                        << b.name << " field at " << f.offset << " = " << v << ": " << err.message;
                    ASSERT_EQ(err.offset, f.offset) << err.message;
                }
            }
        }
    }
    EXPECT_GT(fields_seen, 100u);
}

TEST(WireCheck, StringsMustBeNulTerminatedWithoutInnerNul)
{
    const auto &t = type_of("learn_request_t");
    auto buf = sample(t, 3);
    std::vector<Field> fields;
    ASSERT_EQ(t.walk(buf.data(), buf.size(), nullptr, collect, &fields), MEMTIRL_WIRE_OK);
    ASSERT_EQ(fields.size(), 1u);
    const size_t at = fields[0].offset;
    // Rewrite the method as "ab" + NUL, then damage it.
    std::vector<uint8_t> head(buf.begin(), buf.begin() + long(at));
    std::vector<uint8_t> tail(buf.begin() + long(at + 4 + (size_t(buf[at + 3]) | size_t(buf[at + 2]) << 8)), buf.end());
    auto make = [&](std::vector<uint8_t> str) {
        std::vector<uint8_t> m = head;
        m.push_back(0), m.push_back(0), m.push_back(0), m.push_back(uint8_t(str.size()));
        m.insert(m.end(), str.begin(), str.end());
        m.insert(m.end(), tail.begin(), tail.end());
        return m;
    };
    auto ok = make({'a', 'b', 0});
    EXPECT_EQ(t.check(ok.data(), ok.size(), nullptr), MEMTIRL_WIRE_OK);
    auto no_nul = make({'a', 'b', 'c'});
    EXPECT_EQ(t.check(no_nul.data(), no_nul.size(), nullptr), MEMTIRL_WIRE_STRING);
    auto inner = make({'a', 0, 0});
    EXPECT_EQ(t.check(inner.data(), inner.size(), nullptr), MEMTIRL_WIRE_STRING);
}

TEST(WireCheck, TheCrashingLearnRequestIsRefused)
{
    // The 36-byte datagram that killed memtirl-learner: fingerprint, utime,
    // seq, request_id, then a method length of 0x80000000.
    std::vector<uint8_t> d(36, 0);
    put_be(&d, 0, 8, MEMTIRL_WIRE_FINGERPRINT_learn_request_t);
    put_be(&d, 32, 4, int64_t(int32_t(0x80000000u)));
    memtirl_wire_error_t err;
    ASSERT_EQ(memtirl_wire_check_learn_request_t(d.data(), d.size(), &err), MEMTIRL_WIRE_STRING);
    EXPECT_EQ(err.offset, 32u);
    EXPECT_NE(std::string(err.message).find("learn_request_t.method"), std::string::npos) << err.message;
    EXPECT_NE(std::string(err.message).find("byte 32"), std::string::npos) << err.message;
}

TEST(WireCheck, MethodLongerThanItsMaximumIsRefused)
{
    memtirl_learn_request_t m;
    std::memset(&m, 0, sizeof m);
    std::string method(MEMTIRL_WIRE_MAX_STRING_learn_request_t_method + 1, 'm');
    m.method = method.data();
    std::vector<uint8_t> buf(size_t(memtirl_learn_request_t_encoded_size(&m)));
    memtirl_learn_request_t_encode(buf.data(), 0, int(buf.size()), &m);
    EXPECT_EQ(memtirl_wire_check_learn_request_t(buf.data(), buf.size(), nullptr), MEMTIRL_WIRE_STRING);
    method.pop_back();
    m.method = method.data();
    buf.assign(size_t(memtirl_learn_request_t_encoded_size(&m)), 0);
    memtirl_learn_request_t_encode(buf.data(), 0, int(buf.size()), &m);
    EXPECT_EQ(memtirl_wire_check_learn_request_t(buf.data(), buf.size(), nullptr), MEMTIRL_WIRE_OK);
}

TEST(WireCheck, NestedFieldsAreNamedInMessages)
{
    const auto &t = type_of("learned_model_t");
    for (uint64_t seed = 0; seed < 64; ++seed) {
        auto buf = sample(t, seed);
        std::vector<Field> fields;
        ASSERT_EQ(t.walk(buf.data(), buf.size(), nullptr, collect, &fields), MEMTIRL_WIRE_OK);
        // Field 3 onwards belong to behaviours[0] when there is one (method, error, num_behaviours first).
        if (fields.size() < 5 || fields[2].kind != MEMTIRL_WIRE_FIELD_SIZE) continue;
        auto bad = buf;
        put_be(&bad, fields[4].offset, 4, -1);
        memtirl_wire_error_t err;
        if (t.check(bad.data(), bad.size(), &err) == MEMTIRL_WIRE_SIZE_FIELD &&
            std::string(err.message).find("behaviours[0].num_features") != std::string::npos)
            return;
    }
    FAIL() << "no sample named a nested field";
}

TEST(WireCheck, MoreThanTheLargestEncodingIsOversize)
{
    const auto &t = type_of("demonstration_t");
    std::vector<uint8_t> buf(2 * t.max_size + 1, 0);
    put_be(&buf, 0, 8, t.fingerprint);
    EXPECT_EQ(t.check(buf.data(), buf.size(), nullptr), MEMTIRL_WIRE_OVERSIZE);
    // Up to twice the largest encoding, the walk names the defect: here zero
    // counts, so everything after the fields is trailing.
    buf.resize(2 * t.max_size);
    EXPECT_EQ(t.check(buf.data(), buf.size(), nullptr), MEMTIRL_WIRE_TRAILING);
}

TEST(WireCheck, CountersByReason)
{
    int64_t c[MEMTIRL_WIRE_NUM_COUNTERS] = {};
    memtirl_wire_count(c, MEMTIRL_WIRE_OK);
    memtirl_wire_count(c, MEMTIRL_WIRE_SHORT);
    memtirl_wire_count(c, MEMTIRL_WIRE_TRAILING);
    memtirl_wire_count(c, MEMTIRL_WIRE_TRAILING);
    memtirl_wire_count(c, static_cast<memtirl_wire_reason_t>(99));
    EXPECT_EQ(c[MEMTIRL_WIRE_SHORT - 1], 1);
    EXPECT_EQ(c[MEMTIRL_WIRE_TRAILING - 1], 2);
    int64_t sum = 0;
    for (int64_t v : c) sum += v;
    EXPECT_EQ(sum, 3);
    for (int r = 0; r < MEMTIRL_WIRE_NUM_REASONS; ++r)
        EXPECT_STRNE(memtirl_wire_reason_name(static_cast<memtirl_wire_reason_t>(r)), "unknown");
}

TEST(WireCheck, RandomBytesNeverCrash)
{
    std::mt19937_64 rng(7);
    std::vector<uint8_t> buf;
    for (int i = 0; i < 20000; ++i) {
        const auto &t = memtirl_wire_types[size_t(i) % memtirl_wire_num_types];
        buf.resize(rng() % 300);
        for (auto &x : buf) x = uint8_t(rng());
        if (buf.size() >= 8 && i % 2) put_be(&buf, 0, 8, t.fingerprint); // get past the fingerprint
        memtirl_wire_error_t err;
        auto r = t.check(buf.data(), buf.size(), &err);
        if (r != MEMTIRL_WIRE_OK) {
            EXPECT_NE(err.message[0], 0);
        }
    }
    // Mutated samples: random byte flips in real encodings.
    for (int i = 0; i < 20000; ++i) {
        const auto &t = memtirl_wire_types[size_t(i) % memtirl_wire_num_types];
        auto s = sample(t, uint64_t(i));
        for (int k = 0; k < 3; ++k) s[rng() % s.size()] = uint8_t(rng());
        (void)t.check(s.data(), s.size(), nullptr);
    }
}
