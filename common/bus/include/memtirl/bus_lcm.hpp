// C++ glue for bus authentication over lcm::LCM.
#ifndef MEMTIRL_BUS_LCM_HPP
#define MEMTIRL_BUS_LCM_HPP

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "memtirl/bus_lcm.h"

namespace memtirl {

struct BusAuthDeleter {
    void operator()(memtirl_bus_auth_t *a) const { memtirl_bus_auth_destroy(a); }
};
using BusAuthPtr = std::unique_ptr<memtirl_bus_auth_t, BusAuthDeleter>;

/** Encodes msg, appends the trailer and publishes it. */
template <class Msg>
int bus_publish(memtirl_bus_auth_t *a, lcm::LCM &lcm, const std::string &channel, const Msg &msg)
{
    const int n = msg.getEncodedSize();
    if (n < 0) return -1;
    // Room for the trailer, so that signing does not copy the payload.
    std::vector<uint8_t> buf(static_cast<size_t>(n) + MEMTIRL_BUS_TRAILER_BYTES);
    if (msg.encode(buf.data(), 0, n) != n) return -1;
    return memtirl_bus_auth_publish_buf(a, lcm.getUnderlyingLCM(), channel.c_str(), buf.data(),
                                        static_cast<size_t>(n), buf.size());
}

/** Publishes an already encoded payload with a trailer. */
inline int bus_publish_raw(memtirl_bus_auth_t *a, lcm::LCM &lcm, const std::string &channel,
                           const void *data, size_t len)
{
    return memtirl_bus_auth_publish(a, lcm.getUnderlyingLCM(), channel.c_str(), data, len);
}

namespace detail {
template <class T>
struct BusSub {
    void (*cb)(const lcm::ReceiveBuffer *, const std::string &, T *);
    T *user;
};
template <class T>
void bus_sub_trampoline(const lcm_recv_buf_t *rb, const char *channel, void *u)
{
    auto *s = static_cast<BusSub<T> *>(u);
    lcm::ReceiveBuffer b;
    b.data = rb->data;
    b.data_size = rb->data_size;
    b.recv_utime = rb->recv_utime;
    s->cb(&b, channel, s->user);
}
}  // namespace detail

/**
 * Subscribes a raw-buffer callback (the form of lcm::LCM::subscribeFunction)
 * behind signature verification. The returned holder must outlive the
 * subscription (keep it beside the lcm::LCM object).
 */
template <class T>
class BusSubscription {
public:
    BusSubscription(memtirl_bus_auth_t *a, lcm::LCM &lcm, const std::string &channel,
                    void (*cb)(const lcm::ReceiveBuffer *, const std::string &, T *), T *user)
        : sub_(std::make_unique<detail::BusSub<T>>(detail::BusSub<T>{cb, user}))
    {
        handle_ = memtirl_bus_subscribe(a, lcm.getUnderlyingLCM(), channel.c_str(),
                                        &detail::bus_sub_trampoline<T>, sub_.get());
    }
    lcm_subscription_t *handle() const { return handle_; }

private:
    std::unique_ptr<detail::BusSub<T>> sub_;
    lcm_subscription_t *handle_ = nullptr;
};

namespace detail {
template <class Msg, class T>
struct BusTypedSub {
    void (*cb)(const lcm::ReceiveBuffer *, const std::string &, const Msg *, T *);
    T *user;
};
template <class Msg, class T>
void bus_typed_trampoline(const lcm_recv_buf_t *rb, const char *channel, void *u)
{
    auto *s = static_cast<BusTypedSub<Msg, T> *>(u);
    lcm::ReceiveBuffer b;
    b.data = rb->data;
    b.data_size = rb->data_size;
    b.recv_utime = rb->recv_utime;
    Msg m;
    // Only key holders get here; a message that does not decode to exactly
    // its length is still dropped.
    if (m.decode(rb->data, 0, static_cast<int>(rb->data_size)) != static_cast<int>(rb->data_size))
        return;
    s->cb(&b, channel, &m, s->user);
}
}  // namespace detail

/** As BusSubscription, for the decoded-message form of subscribeFunction. */
template <class Msg, class T>
class BusTypedSubscription {
public:
    BusTypedSubscription(memtirl_bus_auth_t *a, lcm::LCM &lcm, const std::string &channel,
                         void (*cb)(const lcm::ReceiveBuffer *, const std::string &, const Msg *, T *),
                         T *user)
        : sub_(std::make_unique<detail::BusTypedSub<Msg, T>>(detail::BusTypedSub<Msg, T>{cb, user}))
    {
        handle_ = memtirl_bus_subscribe(a, lcm.getUnderlyingLCM(), channel.c_str(),
                                        &detail::bus_typed_trampoline<Msg, T>, sub_.get());
    }
    lcm_subscription_t *handle() const { return handle_; }

private:
    std::unique_ptr<detail::BusTypedSub<Msg, T>> sub_;
    lcm_subscription_t *handle_ = nullptr;
};

}  // namespace memtirl

#endif
