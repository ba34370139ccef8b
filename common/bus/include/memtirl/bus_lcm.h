/* LCM glue for bus authentication: subscribe through a verifying
 * trampoline, publish generated C types with a trailer. */
#ifndef MEMTIRL_BUS_LCM_H
#define MEMTIRL_BUS_LCM_H

#include <stdlib.h>

#include <lcm/lcm.h>

#include "memtirl/bus_auth.h"
#include "memtirl/bus_local.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Help text for the three bus options every process takes. */
#define MEMTIRL_BUS_OPTIONS_HELP                                                              \
    "  --key-file FILE     bus key (default: $MEMTIRL_KEY_FILE); every message sent is\n"     \
    "                      signed and every message received must carry a valid\n"         \
    "                      signature (docs/security.md); create one with memtirl-bus-key\n" \
    "  --no-auth           neither sign nor verify (lcm-spy-only debugging: anyone on the\n" \
    "                      bus may then command this process)\n"                            \
    "  --multi-host        allow an LCM URL with ttl > 0 and datagrams from other hosts\n"  \
    "                      (by default only traffic from this host is received)\n"

/**
 * lcm_subscribe, but the handler only runs for messages that pass
 * memtirl_bus_auth_verify, and sees rbuf->data_size without the trailer.
 * Each subscription keeps its own replay window (LCM hands one buffer to
 * every subscription of a channel in turn, and each must accept it once), so
 * with two subscriptions on one channel every verdict is counted twice.
 * Refusals are counted in the object and logged to stderr at most once a
 * second (prefixed with the name given to memtirl_bus_auth_set_name).
 * The trampoline lives as long as the auth object: destroy lcm first.
 */
lcm_subscription_t *memtirl_bus_subscribe(memtirl_bus_auth_t *a, lcm_t *lcm, const char *channel,
                                          lcm_msg_handler_t handler, void *user);

/** Name used in refusal log lines (copied; default "memtirl"). */
void memtirl_bus_auth_set_name(memtirl_bus_auth_t *a, const char *name);

/**
 * Defines static int <type>_publish_signed(auth, lcm, channel, msg), the
 * signing counterpart of lcm-gen's <type>_publish.
 */
#define MEMTIRL_BUS_DEFINE_PUBLISH(type)                                                      \
    static int type##_publish_signed(memtirl_bus_auth_t *a_, lcm_t *l_, const char *ch_,     \
                                     const type *m_)                                         \
    {                                                                                        \
        int n_ = type##_encoded_size(m_);                                                    \
        if (n_ < 0)                                                                          \
            return -1;                                                                       \
        size_t cap_ = (size_t)n_ + MEMTIRL_BUS_TRAILER_BYTES;                                \
        uint8_t *b_ = (uint8_t *)malloc(cap_);                                               \
        if (!b_)                                                                             \
            return -1;                                                                       \
        int rc_ = -1;                                                                        \
        if (type##_encode(b_, 0, n_, m_) == n_)                                              \
            rc_ = memtirl_bus_auth_publish_buf(a_, l_, ch_, b_, (size_t)n_, cap_);           \
        free(b_);                                                                            \
        return rc_;                                                                          \
    }

/**
 * Memory of @p size zero bytes that lives as long as the auth object (for
 * subscription contexts); NULL when out of memory.
 */
void *memtirl_bus_auth_keep(memtirl_bus_auth_t *a, size_t size);

/**
 * Defines static lcm_subscription_t *<type>_subscribe_signed(auth, lcm,
 * channel, handler, user), the verifying counterpart of lcm-gen's
 * <type>_subscribe: the handler gets messages that carry a valid signature
 * and decode to exactly their length. Unsubscribe with lcm_unsubscribe.
 */
#define MEMTIRL_BUS_DEFINE_SUBSCRIBE(type)                                                    \
    typedef void (*type##_bus_handler_t)(const lcm_recv_buf_t *, const char *, const type *, \
                                         void *);                                            \
    typedef struct type##_bus_sub {                                                          \
        type##_bus_handler_t h;                                                              \
        void *u;                                                                             \
    } type##_bus_sub_t;                                                                      \
    static void type##_bus_trampoline(const lcm_recv_buf_t *rb_, const char *ch_, void *u_)  \
    {                                                                                        \
        type##_bus_sub_t *s_ = (type##_bus_sub_t *)u_;                                       \
        type m_;                                                                             \
        int n_ = type##_decode(rb_->data, 0, (int)rb_->data_size, &m_);                      \
        if (n_ < 0)                                                                          \
            return;                                                                          \
        if (n_ == (int)rb_->data_size)                                                       \
            s_->h(rb_, ch_, &m_, s_->u);                                                     \
        type##_decode_cleanup(&m_);                                                          \
    }                                                                                        \
    static lcm_subscription_t *type##_subscribe_signed(memtirl_bus_auth_t *a_, lcm_t *l_,    \
                                                       const char *ch_, type##_bus_handler_t h_, \
                                                       void *u_)                             \
    {                                                                                        \
        type##_bus_sub_t *s_ = (type##_bus_sub_t *)memtirl_bus_auth_keep(a_, sizeof *s_);    \
        if (!s_)                                                                             \
            return NULL;                                                                     \
        s_->h = h_;                                                                          \
        s_->u = u_;                                                                          \
        return memtirl_bus_subscribe(a_, l_, ch_, type##_bus_trampoline, s_);                \
    }

#ifdef __cplusplus
}
#endif

#endif
