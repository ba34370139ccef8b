#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <sodium.h>
#include <time.h>

#include "memtirl/bus_auth.h"

namespace {

struct Auth {
    memtirl_bus_auth_t *a;
    explicit Auth(memtirl_bus_auth_t *p) : a(p) {}
    ~Auth() { memtirl_bus_auth_destroy(a); }
    Auth(const Auth &) = delete;
    Auth &operator=(const Auth &) = delete;
};

std::vector<uint8_t> key_of(uint8_t fill)
{
    return std::vector<uint8_t>(MEMTIRL_BUS_KEY_BYTES, fill);
}

memtirl_bus_auth_t *make(uint8_t fill, uint64_t sender = 0)
{
    char err[256];
    auto k = key_of(fill);
    memtirl_bus_auth_t *a = memtirl_bus_auth_create(k.data(), sender, err, sizeof err);
    EXPECT_NE(a, nullptr) << err;
    return a;
}

std::vector<uint8_t> sign(memtirl_bus_auth_t *a, const char *chan, const std::vector<uint8_t> &p)
{
    std::vector<uint8_t> m(p);
    m.resize(p.size() + MEMTIRL_BUS_TRAILER_BYTES);
    EXPECT_EQ(memtirl_bus_auth_sign(a, chan, p.data(), p.size(), m.data() + p.size()), 0);
    return m;
}

memtirl_auth_result_t verify(memtirl_bus_auth_t *a, const char *chan, const std::vector<uint8_t> &m,
                             size_t *plen = nullptr)
{
    size_t dummy = 0;
    return memtirl_bus_auth_verify(a, chan, m.data(), m.size(), plen ? plen : &dummy);
}

std::vector<uint8_t> payload(size_t n)
{
    std::vector<uint8_t> p(n);
    for (size_t i = 0; i < n; ++i)
        p[i] = static_cast<uint8_t>(i * 37 + 11);
    return p;
}

uint64_t now_us()
{
    timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

void put64(std::vector<uint8_t> &v, uint64_t x)
{
    for (int i = 7; i >= 0; --i)
        v.push_back(static_cast<uint8_t>(x >> (8 * i)));
}

// XChaCha20's subkey (libsodium's HChaCha20, checked against its published
// vector in HChaCha20MatchesTheDraftVector), then the first keystream block
// and Poly1305 from OpenSSL: an implementation of the documented construction
// that shares only HChaCha20 with the library's.
std::vector<uint8_t> otk_openssl(const std::vector<uint8_t> &key, const uint8_t nonce16[16])
{
    uint8_t subkey[32];
    EXPECT_EQ(crypto_core_hchacha20(subkey, nonce16, key.data(), nullptr), 0);
    // OpenSSL's chacha20 IV is a 32-bit little-endian counter then the
    // 96-bit nonce; XChaCha20's is 0^4 || the last 8 nonce bytes (all zero).
    uint8_t iv[16] = {0};
    std::vector<uint8_t> otk(32, 0);
    EVP_CIPHER_CTX *c = EVP_CIPHER_CTX_new();
    int outl = 0;
    EXPECT_EQ(EVP_EncryptInit_ex(c, EVP_chacha20(), nullptr, subkey, iv), 1);
    EXPECT_EQ(EVP_EncryptUpdate(c, otk.data(), &outl, otk.data(), 32), 1);
    EVP_CIPHER_CTX_free(c);
    return otk;
}

std::vector<uint8_t> poly1305_openssl(const std::vector<uint8_t> &otk, const std::vector<uint8_t> &in)
{
    EVP_MAC *mac = EVP_MAC_fetch(nullptr, "POLY1305", nullptr);
    EVP_MAC_CTX *ctx = EVP_MAC_CTX_new(mac);
    std::vector<uint8_t> tag(16);
    size_t tl = 0;
    EXPECT_EQ(EVP_MAC_init(ctx, otk.data(), otk.size(), nullptr), 1);
    EXPECT_EQ(EVP_MAC_update(ctx, in.data(), in.size()), 1);
    EXPECT_EQ(EVP_MAC_final(ctx, tag.data(), &tl, tag.size()), 1);
    EXPECT_EQ(tl, 16u);
    EVP_MAC_CTX_free(ctx);
    EVP_MAC_free(mac);
    return tag;
}

// A message signed with a chosen sequence, by the separate implementation above.
std::vector<uint8_t> sign_seq(const std::vector<uint8_t> &key, uint64_t sender, uint64_t seq,
                              const char *chan, const std::vector<uint8_t> &p)
{
    std::vector<uint8_t> in;
    const std::string dom = "memtirl-bus-auth";
    in.insert(in.end(), dom.begin(), dom.end());
    in.push_back(MEMTIRL_BUS_AUTH_VERSION);
    in.push_back(static_cast<uint8_t>(std::strlen(chan)));
    in.insert(in.end(), chan, chan + std::strlen(chan));
    std::vector<uint8_t> hdr;
    put64(hdr, sender);
    put64(hdr, seq);
    in.insert(in.end(), hdr.begin(), hdr.end());
    in.insert(in.end(), p.begin(), p.end());
    auto tag = poly1305_openssl(otk_openssl(key, hdr.data()), in);
    std::vector<uint8_t> m(p);
    m.insert(m.end(), hdr.begin(), hdr.end());
    m.insert(m.end(), tag.begin(), tag.end());
    const char magic[] = "MTA1";
    m.insert(m.end(), magic, magic + 4);
    m.push_back(MEMTIRL_BUS_AUTH_VERSION);
    return m;
}

}  // namespace

TEST(BusAuth, RoundTripStripsTrailer)
{
    Auth tx(make(7)), rx(make(7));
    for (size_t n : {size_t(0), size_t(1), size_t(100), size_t(10240)}) {
        auto p = payload(n);
        auto m = sign(tx.a, "ARM_COMMAND", p);
        ASSERT_EQ(m.size(), n + MEMTIRL_BUS_TRAILER_BYTES);
        size_t plen = 999999;
        EXPECT_EQ(verify(rx.a, "ARM_COMMAND", m, &plen), MEMTIRL_AUTH_OK);
        EXPECT_EQ(plen, n);
        if (n) {
            EXPECT_EQ(0, std::memcmp(m.data(), p.data(), n));
        }
    }
    auto c = memtirl_bus_auth_counters(rx.a);
    EXPECT_EQ(c.accepted, 4);
    EXPECT_EQ(c.bad_mac + c.replayed + c.unsigned_msgs + c.unknown_version, 0);
}

// draft-irtf-cfrg-xchacha-03, section 2.2.1.
TEST(BusAuth, HChaCha20MatchesTheDraftVector)
{
    uint8_t key[32], nonce[16], out[32];
    for (int i = 0; i < 32; ++i)
        key[i] = static_cast<uint8_t>(i);
    const uint8_t n[16] = {0, 0, 0, 0x09, 0, 0, 0, 0x4a, 0, 0, 0, 0, 0x31, 0x41, 0x59, 0x27};
    std::memcpy(nonce, n, 16);
    const uint8_t want[32] = {0x82, 0x41, 0x3b, 0x42, 0x27, 0xb2, 0x7b, 0xfe, 0xd3, 0x0e, 0x42,
                              0x50, 0x8a, 0x87, 0x7d, 0x73, 0xa0, 0xf9, 0xe4, 0xd5, 0x8a, 0x74,
                              0xa8, 0x53, 0xc1, 0x2e, 0xc4, 0x13, 0x26, 0xd3, 0xec, 0xdc};
    ASSERT_EQ(crypto_core_hchacha20(out, nonce, key, nullptr), 0);
    EXPECT_EQ(0, std::memcmp(out, want, 32));
}

TEST(BusAuth, TrailerLayout)
{
    // The trailer layout is fixed: sender, sequence, MAC, magic, version.
    Auth tx(make(1, 0x0102030405060708ull));
    auto m = sign(tx.a, "X", payload(3));
    const uint8_t *t = m.data() + 3;
    EXPECT_EQ(t[0], 1);
    EXPECT_EQ(t[7], 8);
    EXPECT_EQ(MEMTIRL_BUS_TRAILER_BYTES, 37);
    EXPECT_EQ(std::string(reinterpret_cast<const char *>(t + 32), 4), "MTA1");
    EXPECT_EQ(t[36], 2);
    EXPECT_EQ(t[36], MEMTIRL_BUS_AUTH_VERSION);
    EXPECT_EQ(memtirl_bus_auth_sender(tx.a), 0x0102030405060708ull);
}

TEST(BusAuth, SignerMatchesIndependentMac)
{
    const auto key = key_of(3);
    Auth tx(make(3, 77));
    auto p = payload(100);
    auto m = sign(tx.a, "LEARNED_MODEL", p);
    uint64_t seq = 0;
    for (int k = 0; k < 8; ++k)
        seq = (seq << 8) | m[100 + 8 + k];
    EXPECT_EQ(m, sign_seq(key, 77, seq, "LEARNED_MODEL", p));
}

// The MAC is streamed in four pieces: check it against the one-shot
// computation for every alignment of the pieces to Poly1305's 16-byte blocks
// (payloads 0..299, channel names of every seventh length) and for large
// payloads.
TEST(BusAuth, SignerMatchesIndependentMacAtBlockBoundaries)
{
    const auto key = key_of(5);
    Auth tx(make(5, 99));
    const std::string chan(63, 'C');
    int checked = 0;
    for (size_t clen = 1; clen <= chan.size(); clen += 7) {
        const std::string c = chan.substr(0, clen);
        for (size_t n = 0; n < 300; ++n) {
            auto p = payload(n);
            auto m = sign(tx.a, c.c_str(), p);
            uint64_t seq = 0;
            for (int k = 0; k < 8; ++k)
                seq = (seq << 8) | m[n + 8 + k];
            ASSERT_EQ(m, sign_seq(key, 99, seq, c.c_str(), p)) << "channel " << clen << " payload " << n;
            ++checked;
        }
    }
    for (size_t n : {size_t(3054), size_t(8417), size_t(65536 + 13)}) {
        auto p = payload(n);
        auto m = sign(tx.a, "DEMONSTRATION", p);
        uint64_t seq = 0;
        for (int k = 0; k < 8; ++k)
            seq = (seq << 8) | m[n + 8 + k];
        ASSERT_EQ(m, sign_seq(key, 99, seq, "DEMONSTRATION", p)) << "payload " << n;
        ++checked;
    }
    EXPECT_EQ(checked, 9 * 300 + 3);
}

TEST(BusAuth, WrongKeyAndUnsignedRefused)
{
    Auth tx(make(7)), rx(make(8));
    auto p = payload(100);
    EXPECT_EQ(verify(rx.a, "ARM_COMMAND", sign(tx.a, "ARM_COMMAND", p)), MEMTIRL_AUTH_BAD_MAC);
    EXPECT_EQ(verify(rx.a, "ARM_COMMAND", p), MEMTIRL_AUTH_UNSIGNED);
    EXPECT_EQ(verify(rx.a, "ARM_COMMAND", payload(3)), MEMTIRL_AUTH_UNSIGNED);
    std::vector<uint8_t> empty;
    EXPECT_EQ(verify(rx.a, "ARM_COMMAND", empty), MEMTIRL_AUTH_UNSIGNED);
    auto c = memtirl_bus_auth_counters(rx.a);
    EXPECT_EQ(c.bad_mac, 1);
    EXPECT_EQ(c.unsigned_msgs, 3);
    EXPECT_EQ(c.accepted, 0);
}

TEST(BusAuth, EveryTamperedBitRefused)
{
    Auth tx(make(7));
    auto p = payload(100);
    auto m = sign(tx.a, "SIM_CONTROL", p);
    // Flip each bit of payload, sender, sequence and MAC in turn.
    const size_t macd = p.size() + 16 + MEMTIRL_BUS_MAC_BYTES;
    for (size_t byte = 0; byte < macd; ++byte)
        for (int bit = 0; bit < 8; ++bit) {
            Auth rx(make(7));
            auto t = m;
            t[byte] ^= static_cast<uint8_t>(1u << bit);
            ASSERT_EQ(verify(rx.a, "SIM_CONTROL", t), MEMTIRL_AUTH_BAD_MAC)
                << "byte " << byte << " bit " << bit;
        }
    // The channel is covered too: one bit of the name, or another channel.
    Auth rx(make(7));
    EXPECT_EQ(verify(rx.a, "SIM_CONTROm", m), MEMTIRL_AUTH_BAD_MAC);
    EXPECT_EQ(verify(rx.a, "ARM_COMMAND", m), MEMTIRL_AUTH_BAD_MAC);
    EXPECT_EQ(verify(rx.a, "SIM_CONTROL", m), MEMTIRL_AUTH_OK);
}

TEST(BusAuth, MagicOrVersionChangesAreClassified)
{
    Auth tx(make(7)), rx(make(7));
    auto m = sign(tx.a, "C", payload(20));
    auto v = m;
    v.back() = 1;  // version 1 (HMAC-SHA256) is no longer accepted
    EXPECT_EQ(verify(rx.a, "C", v), MEMTIRL_AUTH_UNKNOWN_VERSION);
    auto g = m;
    g[g.size() - 2] ^= 1;
    EXPECT_EQ(verify(rx.a, "C", g), MEMTIRL_AUTH_UNSIGNED);
    // Truncating the payload makes the trailer cover other bytes.
    std::vector<uint8_t> cut(m.begin() + 1, m.end());
    EXPECT_EQ(verify(rx.a, "C", cut), MEMTIRL_AUTH_BAD_MAC);
    auto c = memtirl_bus_auth_counters(rx.a);
    EXPECT_EQ(c.unknown_version, 1);
}

TEST(BusAuth, ReplayRefusedAndCountedPerChannel)
{
    Auth tx(make(7)), rx(make(7));
    auto a1 = sign(tx.a, "A", payload(10));
    auto b1 = sign(tx.a, "B", payload(10));
    auto a2 = sign(tx.a, "A", payload(10));
    EXPECT_EQ(verify(rx.a, "A", a1), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "A", a1), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "B", b1), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "A", a2), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "A", a2), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "B", b1), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(memtirl_bus_auth_counters(rx.a).replayed, 3);
}

TEST(BusAuth, SequenceStrictlyIncreasesEvenWithinAMicrosecond)
{
    Auth tx(make(7));
    uint64_t prev = 0;
    for (int i = 0; i < 1000; ++i) {
        auto m = sign(tx.a, "A", payload(1));
        uint64_t seq = 0;
        for (int k = 0; k < 8; ++k)
            seq = (seq << 8) | m[1 + 8 + k];
        ASSERT_GT(seq, prev);
        prev = seq;
    }
}

namespace {

// Signs with a chosen sequence by driving a fresh signer: the signer's
// sequence is max(last + 1, now), so these tests build messages whose
// sequences are offsets from a base taken at one instant.
struct Seqs {
    std::vector<std::vector<uint8_t>> msgs;
    std::vector<uint64_t> seqs;
};

Seqs sign_many(memtirl_bus_auth_t *tx, const char *chan, int n)
{
    Seqs s;
    for (int i = 0; i < n; ++i) {
        s.msgs.push_back(sign(tx, chan, payload(8)));
        uint64_t seq = 0;
        for (int k = 0; k < 8; ++k)
            seq = (seq << 8) | s.msgs.back()[8 + 8 + k];
        s.seqs.push_back(seq);
    }
    return s;
}

}  // namespace

TEST(BusAuth, WindowEdgesAndOldSequenceAfterSlide)
{
    Auth tx(make(7)), rx(make(7));
    // Sequences are strictly increasing but may skip (they follow the
    // clock); find a run of W+2 messages with consecutive sequences by
    // signing fast enough, else check with the actual gaps.
    const int W = MEMTIRL_BUS_REPLAY_WINDOW;
    Seqs s = sign_many(tx.a, "A", 3 * W);
    const int top = 3 * W - 1;
    // Deliver the newest first: the window's top is its sequence.
    ASSERT_EQ(verify(rx.a, "A", s.msgs[top]), MEMTIRL_AUTH_OK);
    // Everything strictly inside the window is accepted once, out of order.
    int inside = 0, below = 0;
    for (int i = top - 1; i >= 0; --i) {
        uint64_t back = s.seqs[top] - s.seqs[i];
        auto r = verify(rx.a, "A", s.msgs[i]);
        if (back < static_cast<uint64_t>(W)) {
            ++inside;
            EXPECT_EQ(r, MEMTIRL_AUTH_OK) << "back " << back;
            EXPECT_EQ(verify(rx.a, "A", s.msgs[i]), MEMTIRL_AUTH_REPLAYED);
        } else {
            ++below;
            EXPECT_EQ(r, MEMTIRL_AUTH_REPLAYED) << "back " << back;
        }
    }
    EXPECT_GT(inside, 0);
    EXPECT_GT(below, 0);
}

TEST(BusAuth, WindowExactEdgeWithChosenSequences)
{
    // Messages built by an independent MAC computation with chosen
    // sequences: this checks the MAC construction and the exact edges.
    const auto key = key_of(7);
    const int W = MEMTIRL_BUS_REPLAY_WINDOW;
    const uint64_t base = now_us() + 1000000;
    Auth rx(make(7));
    auto p = payload(16);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - (W - 1), "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - W, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - (W - 1), "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - 1, "E", p)), MEMTIRL_AUTH_OK);
    // Slide by exactly 1: base - (W - 1) falls out, base - 1 stays known.
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 1, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - (W - 1), "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - (W - 2), "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - (W - 2), "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - 1, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - 2, "E", p)), MEMTIRL_AUTH_OK);
    // Slide by 64 and by 65 (word boundary): earlier marks move with it.
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 65, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 1, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base - 2, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 2, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 129, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 2, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 65, "E", p)), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 3, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 1, "E", p)), MEMTIRL_AUTH_REPLAYED);  // 128 back
    // A jump beyond the window forgets everything below it.
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 10000, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 9999, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 5, base + 129, "E", p)), MEMTIRL_AUTH_REPLAYED);
    // The same sequence from another sender or on another channel is its own.
    EXPECT_EQ(verify(rx.a, "E", sign_seq(key, 6, base, "E", p)), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "F", sign_seq(key, 5, base, "F", p)), MEMTIRL_AUTH_OK);
}

TEST(BusAuth, SlideKeepsBitsAcrossWordBoundaries)
{
    // Accept a message, slide by a few, then by more than 64, then replay
    // the earlier ones: all must still be known while inside the window.
    Auth tx(make(7)), rx(make(7));
    Seqs s = sign_many(tx.a, "S", 600);
    std::vector<int> order;
    for (int i = 0; i < 600; i += 7)
        order.push_back(i);
    for (int i : order)
        ASSERT_EQ(verify(rx.a, "S", s.msgs[i]), MEMTIRL_AUTH_OK) << i;
    uint64_t top = s.seqs[order.back()];
    for (int i : order) {
        auto r = verify(rx.a, "S", s.msgs[i]);
        EXPECT_EQ(r, MEMTIRL_AUTH_REPLAYED) << i << " back " << top - s.seqs[i];
    }
    // Messages never delivered inside the window are still accepted.
    for (int i = 599; i > 0; --i) {
        if (i % 7 == 0) continue;
        uint64_t back = top > s.seqs[i] ? top - s.seqs[i] : 0;
        if (s.seqs[i] > top) continue;
        auto r = verify(rx.a, "S", s.msgs[i]);
        if (back < MEMTIRL_BUS_REPLAY_WINDOW)
            EXPECT_EQ(r, MEMTIRL_AUTH_OK) << i << " back " << back;
        else
            EXPECT_EQ(r, MEMTIRL_AUTH_REPLAYED) << i << " back " << back;
    }
}

TEST(BusAuth, OldMessageRefusedByAgeBound)
{
    Auth tx(make(7)), rx(make(7));
    auto m = sign(tx.a, "A", payload(5));
    memtirl_bus_auth_set_max_age(rx.a, 1000);  // 1 ms
    usleep(5000);
    EXPECT_EQ(verify(rx.a, "A", m), MEMTIRL_AUTH_REPLAYED);
    memtirl_bus_auth_set_max_age(rx.a, 0);
    EXPECT_EQ(verify(rx.a, "A", m), MEMTIRL_AUTH_OK);
}

TEST(BusAuth, EvictionRaisesFloorSoEvictedSendersCannotBeReplayed)
{
    Auth rx(make(7));
    // An old message of a sender that will be evicted.
    Auth victim(make(7, 42));
    auto old1 = sign(victim.a, "V", payload(4));
    auto old2 = sign(victim.a, "V", payload(4));
    ASSERT_EQ(verify(rx.a, "V", old2), MEMTIRL_AUTH_OK);
    // Fill every slot with other (sender, channel) pairs.
    for (int i = 0; i < MEMTIRL_BUS_REPLAY_SLOTS; ++i) {
        Auth s(make(7, 1000 + i));
        ASSERT_EQ(verify(rx.a, ("C" + std::to_string(i)).c_str(),
                         sign(s.a, ("C" + std::to_string(i)).c_str(), payload(4))),
                  MEMTIRL_AUTH_OK);
    }
    auto c = memtirl_bus_auth_counters(rx.a);
    EXPECT_GE(c.evictions, 1);
    // The victim's older message, never seen, is now below the floor.
    EXPECT_EQ(verify(rx.a, "V", old1), MEMTIRL_AUTH_REPLAYED);
    EXPECT_EQ(verify(rx.a, "V", old2), MEMTIRL_AUTH_REPLAYED);
    // A fresh message of the victim is accepted.
    EXPECT_EQ(verify(rx.a, "V", sign(victim.a, "V", payload(4))), MEMTIRL_AUTH_OK);
}

TEST(BusAuth, ForgedMessagesDoNotTouchTheReplayTable)
{
    Auth rx(make(7)), attacker(make(9));
    for (int i = 0; i < 3 * MEMTIRL_BUS_REPLAY_SLOTS; ++i) {
        Auth s(make(9, 5000 + i));
        EXPECT_EQ(verify(rx.a, "X", sign(s.a, "X", payload(4))), MEMTIRL_AUTH_BAD_MAC);
    }
    EXPECT_EQ(memtirl_bus_auth_counters(rx.a).evictions, 0);
}

TEST(BusAuth, RecordedCheckIgnoresReplaysButNotForgeries)
{
    Auth tx(make(7)), rx(make(7)), wrong(make(8));
    auto p = payload(40);
    auto m = sign(tx.a, "L", p);
    size_t plen = 0;
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(memtirl_bus_auth_check_recorded(rx.a, "L", m.data(), m.size(), &plen), MEMTIRL_AUTH_OK);
        EXPECT_EQ(plen, p.size());
    }
    EXPECT_EQ(memtirl_bus_auth_check_recorded(wrong.a, "L", m.data(), m.size(), &plen), MEMTIRL_AUTH_BAD_MAC);
    EXPECT_EQ(memtirl_bus_auth_check_recorded(rx.a, "L", p.data(), p.size(), &plen), MEMTIRL_AUTH_UNSIGNED);
    EXPECT_EQ(memtirl_bus_auth_check_recorded(rx.a, "M", m.data(), m.size(), &plen), MEMTIRL_AUTH_BAD_MAC);
    // It leaves the live window alone: the live check still accepts once.
    EXPECT_EQ(verify(rx.a, "L", m), MEMTIRL_AUTH_OK);
    EXPECT_EQ(verify(rx.a, "L", m), MEMTIRL_AUTH_REPLAYED);
}

TEST(BusAuth, DisabledPassesAndStripsTrailers)
{
    char err[128];
    Auth off(memtirl_bus_auth_create_disabled(err, sizeof err));
    ASSERT_NE(off.a, nullptr);
    EXPECT_FALSE(memtirl_bus_auth_enabled(off.a));
    Auth tx(make(7));
    auto p = payload(30);
    size_t plen = 0;
    EXPECT_EQ(verify(off.a, "A", p, &plen), MEMTIRL_AUTH_OK);
    EXPECT_EQ(plen, p.size());
    EXPECT_EQ(verify(off.a, "A", sign(tx.a, "A", p), &plen), MEMTIRL_AUTH_OK);
    EXPECT_EQ(plen, p.size());
    uint8_t t[MEMTIRL_BUS_TRAILER_BYTES];
    EXPECT_EQ(memtirl_bus_auth_sign(off.a, "A", p.data(), p.size(), t), -1);
}

namespace {

std::string temp_path(const char *name)
{
    const char *d = std::getenv("TMPDIR");
    std::string base = (d && *d) ? d : "/tmp";
    return base + "/bus_auth_test_" + std::to_string(getpid()) + "_" + name;
}

}  // namespace

TEST(BusKey, GenerateLoadAndRefuseLoosePermissions)
{
    char err[512];
    std::string f = temp_path("key");
    unlink(f.c_str());
    ASSERT_EQ(memtirl_bus_key_generate(f.c_str(), err, sizeof err), 0) << err;
    struct stat st;
    ASSERT_EQ(stat(f.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    // Generating over an existing file is refused.
    EXPECT_EQ(memtirl_bus_key_generate(f.c_str(), err, sizeof err), -1);
    uint8_t k1[MEMTIRL_BUS_KEY_BYTES];
    ASSERT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), 0) << err;

    for (mode_t m : {0640, 0604, 0660, 0620, 0602}) {
        chmod(f.c_str(), m);
        EXPECT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), -1) << std::oct << m;
        EXPECT_NE(std::strstr(err, "chmod 600"), nullptr) << err;
    }
    chmod(f.c_str(), 0400);
    EXPECT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), 0) << err;

    // Not owned by this user (only testable as root).
    if (geteuid() == 0) {
        ASSERT_EQ(chown(f.c_str(), 12345, 12345), 0);
        EXPECT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), -1);
        EXPECT_NE(std::strstr(err, "owned by uid 12345"), nullptr) << err;
    }
    unlink(f.c_str());

    // A directory, a missing file, malformed contents.
    EXPECT_EQ(memtirl_bus_key_load("/", k1, err, sizeof err), -1);
    EXPECT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), -1);
    EXPECT_NE(std::strstr(err, f.c_str()), nullptr);
    const std::vector<std::string> bads = {"abc\n", "zz", "", std::string(66, 'a'), std::string(63, 'b'),
                                           std::string(64, 'c') + " x"};
    for (const std::string &bs : bads) {
        const char *bad = bs.c_str();
        FILE *o = std::fopen(f.c_str(), "w");
        ASSERT_NE(o, nullptr);
        std::fputs(bad, o);
        std::fclose(o);
        chmod(f.c_str(), 0600);
        EXPECT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), -1) << bad;
        EXPECT_NE(std::strstr(err, "64 hexadecimal digits"), nullptr) << err;
        unlink(f.c_str());
    }
    {
        FILE *o = std::fopen(f.c_str(), "w");
        ASSERT_NE(o, nullptr);
        std::fputs(("  " + std::string(64, 'A') + "\n\n").c_str(), o);
        std::fclose(o);
        chmod(f.c_str(), 0600);
        ASSERT_EQ(memtirl_bus_key_load(f.c_str(), k1, err, sizeof err), 0) << err;
        for (uint8_t b : k1)
            EXPECT_EQ(b, 0xAA);
        unlink(f.c_str());
    }
}

TEST(BusKey, FromOptionsRequiresAKeyOrExplicitNoAuth)
{
    char err[512];
    unsetenv("MEMTIRL_KEY_FILE");
    EXPECT_EQ(memtirl_bus_auth_from_options(nullptr, 0, err, sizeof err), nullptr);
    EXPECT_NE(std::strstr(err, "--no-auth"), nullptr);
    Auth off(memtirl_bus_auth_from_options(nullptr, 1, err, sizeof err));
    ASSERT_NE(off.a, nullptr);
    EXPECT_FALSE(memtirl_bus_auth_enabled(off.a));

    std::string f = temp_path("envkey");
    unlink(f.c_str());
    ASSERT_EQ(memtirl_bus_key_generate(f.c_str(), err, sizeof err), 0) << err;
    setenv("MEMTIRL_KEY_FILE", f.c_str(), 1);
    Auth on(memtirl_bus_auth_from_options(nullptr, 0, err, sizeof err));
    ASSERT_NE(on.a, nullptr) << err;
    EXPECT_TRUE(memtirl_bus_auth_enabled(on.a));
    // --key-file wins over the environment.
    EXPECT_EQ(memtirl_bus_auth_from_options("/nonexistent/key", 0, err, sizeof err), nullptr);
    EXPECT_NE(std::strstr(err, "/nonexistent/key"), nullptr);
    unsetenv("MEMTIRL_KEY_FILE");
    unlink(f.c_str());
}
