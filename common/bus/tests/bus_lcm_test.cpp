// The LCM glue over the in-process memq:// provider: signed messages reach
// the handler without their trailer, everything else is refused and counted.
#include <gtest/gtest.h>

#include <lcm/lcm.h>

#include <cstring>
#include <vector>

#include "memtirl/bus_lcm.hpp"
#include "memtirl_sim_control_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sim_control_t)
MEMTIRL_BUS_DEFINE_SUBSCRIBE(memtirl_sim_control_t)

namespace {

struct Seen {
    std::vector<std::vector<uint8_t>> raw;
    std::vector<int> commands;
};

void on_raw(const lcm_recv_buf_t *rb, const char *, void *u)
{
    auto *s = static_cast<Seen *>(u);
    const auto *p = static_cast<const uint8_t *>(rb->data);
    s->raw.emplace_back(p, p + rb->data_size);
}

void on_typed(const lcm_recv_buf_t *, const char *, const memtirl_sim_control_t *m, void *u)
{
    static_cast<Seen *>(u)->commands.push_back(m->command);
}

memtirl::BusAuthPtr make(uint8_t fill)
{
    uint8_t key[MEMTIRL_BUS_KEY_BYTES];
    std::memset(key, fill, sizeof key);
    char err[256];
    memtirl::BusAuthPtr a(memtirl_bus_auth_create(key, 0, err, sizeof err));
    EXPECT_TRUE(a) << err;
    return a;
}

void drain(lcm_t *lcm)
{
    while (lcm_handle_timeout(lcm, 10) > 0) {
    }
}

}  // namespace

TEST(BusLcm, SignedMessagesArriveStrippedOthersAreCounted)
{
    lcm_t *lcm = lcm_create("memq://");
    ASSERT_NE(lcm, nullptr);
    auto rx = make(1), tx = make(1), wrong = make(2);
    Seen raw, typed;
    ASSERT_NE(memtirl_bus_subscribe(rx.get(), lcm, "SIM_CONTROL", on_raw, &raw), nullptr);
    ASSERT_NE(memtirl_sim_control_t_subscribe_signed(rx.get(), lcm, "SIM_CONTROL", on_typed, &typed),
              nullptr);

    memtirl_sim_control_t c{};
    c.command = MEMTIRL_SIM_CONTROL_T_COMMAND_PAUSE;
    ASSERT_EQ(memtirl_sim_control_t_publish_signed(tx.get(), lcm, "SIM_CONTROL", &c), 0);
    drain(lcm);
    ASSERT_EQ(raw.raw.size(), 1u);
    EXPECT_EQ(static_cast<int>(raw.raw[0].size()), memtirl_sim_control_t_encoded_size(&c));
    ASSERT_EQ(typed.commands.size(), 1u);
    EXPECT_EQ(typed.commands[0], MEMTIRL_SIM_CONTROL_T_COMMAND_PAUSE);

    // Unsigned (lcm-gen's own publish), wrongly signed, and a verbatim copy.
    memtirl_sim_control_t_publish(lcm, "SIM_CONTROL", &c);
    memtirl_sim_control_t_publish_signed(wrong.get(), lcm, "SIM_CONTROL", &c);
    std::vector<uint8_t> msg(raw.raw[0]);
    msg.resize(msg.size() + MEMTIRL_BUS_TRAILER_BYTES);
    ASSERT_EQ(memtirl_bus_auth_sign(tx.get(), "SIM_CONTROL", msg.data(), raw.raw[0].size(),
                                    msg.data() + raw.raw[0].size()),
              0);
    lcm_publish(lcm, "SIM_CONTROL", msg.data(), static_cast<unsigned>(msg.size()));
    lcm_publish(lcm, "SIM_CONTROL", msg.data(), static_cast<unsigned>(msg.size()));
    drain(lcm);
    EXPECT_EQ(raw.raw.size(), 2u);  // the first copy only
    EXPECT_EQ(typed.commands.size(), 2u);
    // Two subscriptions on one channel, each with its own window: the second
    // one of a dispatch is not taken for a replay, and each one counts.
    auto n = memtirl_bus_auth_counters(rx.get());
    EXPECT_EQ(n.accepted, 2 * 2);
    EXPECT_EQ(n.unsigned_msgs, 2);
    EXPECT_EQ(n.bad_mac, 2);
    EXPECT_EQ(n.replayed, 2);
    lcm_destroy(lcm);
}

TEST(BusLcm, DisabledObjectPublishesBareEncodings)
{
    lcm_t *lcm = lcm_create("memq://");
    ASSERT_NE(lcm, nullptr);
    char err[128];
    memtirl::BusAuthPtr off(memtirl_bus_auth_create_disabled(err, sizeof err));
    Seen raw;
    lcm_subscribe(lcm, "X", on_raw, &raw);
    const uint8_t payload[5] = {1, 2, 3, 4, 5};
    ASSERT_EQ(memtirl_bus_auth_publish(off.get(), lcm, "X", payload, sizeof payload), 0);
    drain(lcm);
    ASSERT_EQ(raw.raw.size(), 1u);
    EXPECT_EQ(raw.raw[0].size(), sizeof payload);
    lcm_destroy(lcm);
}

TEST(BusLcm, PublishInPlaceSignsWithoutCopyingAndRefusesAShortBuffer)
{
    lcm_t *lcm = lcm_create("memq://");
    ASSERT_NE(lcm, nullptr);
    auto rx = make(4), tx = make(4);
    Seen raw;
    ASSERT_NE(memtirl_bus_subscribe(rx.get(), lcm, "X", on_raw, &raw), nullptr);
    std::vector<uint8_t> buf(300 + MEMTIRL_BUS_TRAILER_BYTES);
    for (size_t i = 0; i < 300; ++i)
        buf[i] = static_cast<uint8_t>(i * 5 + 1);
    const std::vector<uint8_t> want(buf.begin(), buf.begin() + 300);
    // One byte short of the trailer: refused, nothing sent.
    EXPECT_EQ(memtirl_bus_auth_publish_buf(tx.get(), lcm, "X", buf.data(), 300, buf.size() - 1), -1);
    ASSERT_EQ(memtirl_bus_auth_publish_buf(tx.get(), lcm, "X", buf.data(), 300, buf.size()), 0);
    drain(lcm);
    ASSERT_EQ(raw.raw.size(), 1u);
    EXPECT_EQ(raw.raw[0], want);
    auto n = memtirl_bus_auth_counters(rx.get());
    EXPECT_EQ(n.accepted, 1);
    EXPECT_EQ(n.bad_mac + n.unsigned_msgs + n.replayed, 0);
    lcm_destroy(lcm);
}
