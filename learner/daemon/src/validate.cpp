#include "memtirl/daemon/validate.hpp"

#include <cstdio>

#include "memtirl/demonstration_label_t.hpp"
#include "memtirl/demonstration_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"

namespace memtirl::daemon {

const char *reject_name(Reject r)
{
    switch (r) {
    case Reject::kNone: return "none";
    case Reject::kDecode: return "decode";
    case Reject::kRange: return "range";
    case Reject::kInadmissible: return "inadmissible";
    case Reject::kLength: return "length";
    case Reject::kNonfinite: return "nonfinite";
    case Reject::kSize: return "size";
    case Reject::kRequest: return "request";
    }
    return "?";
}

namespace {

// LCM encodes integers big-endian.
int64_t be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    return static_cast<int64_t>(v);
}
int32_t be32(const uint8_t *p)
{
    return static_cast<int32_t>((uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) |
                                (uint32_t(p[2]) << 8) | uint32_t(p[3]));
}
int16_t be16(const uint8_t *p) { return static_cast<int16_t>((uint16_t(p[0]) << 8) | p[1]); }

void say(std::string *why, const char *fmt, long a = 0, long b = 0, long c = 0)
{
    if (!why) return;
    char buf[160];
    std::snprintf(buf, sizeof buf, fmt, a, b, c);
    *why = buf;
}

// fingerprint, utime, seq, demo_id, mdp_num_states, num_actions
constexpr size_t kDemoFixedHead = 8 + 8 + 8 + 8 + 4 + 4;
// sender_id, after the states
constexpr size_t kDemoSenderBytes = 8;

bool wire_ok(memtirl_wire_check_fn check, const uint8_t *data, size_t len, std::string *why,
             memtirl_wire_reason_t *wire, Reject *r)
{
    const memtirl_wire_reason_t w = wire_check(check, data, len, why);
    if (wire) *wire = w;
    *r = reject_of_wire(w);
    return w == MEMTIRL_WIRE_OK;
}

// om_trajectory_check's contract for any MDP: 0 if every step is admissible
// and possible, else the 1-based index of the first bad step.
int mdp_trajectory_check(const learner::TabularMdp &mdp, const int32_t *states, const int32_t *actions,
                         int32_t num_actions)
{
    for (int32_t t = 0; t < num_actions; ++t) {
        const int r = mdp.row_of(states[t], actions[t]);
        if (r < 0 || !(mdp.P.coeff(r, states[t + 1]) > 0.0)) return t + 1;
    }
    return 0;
}

} // namespace

Reject reject_of_wire(memtirl_wire_reason_t r)
{
    switch (r) {
    case MEMTIRL_WIRE_OK: return Reject::kNone;
    case MEMTIRL_WIRE_SIZE_FIELD:
    case MEMTIRL_WIRE_OVERSIZE: return Reject::kSize;
    default: return Reject::kDecode;
    }
}

memtirl_wire_reason_t wire_check(memtirl_wire_check_fn check, const uint8_t *data, size_t len,
                                 std::string *why)
{
    memtirl_wire_error_t err;
    const memtirl_wire_reason_t r = check(data, len, &err);
    if (r != MEMTIRL_WIRE_OK && why) *why = err.message;
    return r;
}

size_t max_demonstration_bytes()
{
    return MEMTIRL_WIRE_MAX_SIZE_demonstration_t;
}

Reject parse_demonstration(const uint8_t *data, size_t len, Demo *out, std::string *why,
                           memtirl_wire_reason_t *wire, const learner::TabularMdp *mdp)
{
    Reject r;
    if (!wire_ok(memtirl_wire_check_demonstration_t, data, len, why, wire, &r)) return r;
    // The layout is now known good: fixed offsets and both counts are in range.
    const int64_t demo_id = be64(data + 24);
    const int32_t mdp_states = be32(data + 32);
    const int32_t num_actions = be32(data + 36);
    const size_t after_actions = kDemoFixedHead + size_t(num_actions);
    const int32_t num_states = be32(data + after_actions);
    if (num_actions < 1) {
        say(why, "demo %ld: num_actions %ld outside 1..%ld", long(demo_id), long(num_actions),
            long(memtirl::demonstration_t::MAX_STEPS));
        return Reject::kLength;
    }
    if (num_states != num_actions + 1) {
        say(why, "demo %ld: num_states %ld != num_actions + 1 = %ld", long(demo_id),
            long(num_states), long(num_actions) + 1);
        return Reject::kLength;
    }
    const int32_t S = mdp ? mdp->num_states : OM_NUM_STATES;
    const int32_t A = mdp ? mdp->num_actions : OM_NUM_ACTIONS;
    if (mdp_states != S) {
        say(why, "demo %ld: mdp_num_states %ld, this MDP has %ld", long(demo_id),
            long(mdp_states), long(S));
        return Reject::kRange;
    }
    Demo d;
    d.id = demo_id;
    d.sender = be64(data + len - kDemoSenderBytes);  // the wire check proved len exact
    d.actions.resize(size_t(num_actions));
    d.states.resize(size_t(num_states));
    int32_t states32[memtirl::demonstration_t::MAX_STEPS + 1];
    int32_t actions32[memtirl::demonstration_t::MAX_STEPS];
    for (int32_t i = 0; i < num_actions; ++i) {
        d.actions[size_t(i)] = static_cast<int8_t>(data[kDemoFixedHead + size_t(i)]);
        actions32[i] = d.actions[size_t(i)];
        if (actions32[i] < 0 || actions32[i] >= A) {
            say(why, "demo %ld: action %ld at step %ld out of range", long(demo_id),
                long(actions32[i]), long(i));
            return Reject::kRange;
        }
    }
    for (int32_t i = 0; i < num_states; ++i) {
        d.states[size_t(i)] = be16(data + after_actions + 4 + 2 * size_t(i));
        states32[i] = d.states[size_t(i)];
        if (states32[i] < 0 || states32[i] >= S) {
            say(why, "demo %ld: state %ld at index %ld out of range", long(demo_id),
                long(states32[i]), long(i));
            return Reject::kRange;
        }
    }
    const int bad = mdp ? mdp_trajectory_check(*mdp, states32, actions32, num_actions)
                        : om_trajectory_check(states32, actions32, num_actions);
    if (bad != 0) {
        // Indices were range-checked above, so a failure is admissibility or dynamics.
        const long step = bad < 0 ? -bad : bad;
        say(why, "demo %ld: step %ld is inadmissible or impossible", long(demo_id), step);
        return Reject::kInadmissible;
    }
    if (out) *out = std::move(d);
    return Reject::kNone;
}

Reject parse_request(const uint8_t *data, size_t len, Request *out, std::string *why,
                     memtirl_wire_reason_t *wire)
{
    Reject r;
    if (!wire_ok(memtirl_wire_check_learn_request_t, data, len, why, wire, &r)) return r;
    memtirl::learn_request_t msg;
    if (msg.decode(data, 0, static_cast<int>(len)) != static_cast<int>(len)) {
        // Cannot happen after the wire check; kept so that a generator bug is a rejection.
        say(why, "learn request does not decode (%ld bytes)", long(len));
        return Reject::kDecode;
    }
    if (msg.method.empty() || msg.method.size() > kMaxMethodName) {
        say(why, "request %ld: method name of %ld characters", long(msg.request_id),
            long(msg.method.size()));
        return Reject::kRequest;
    }
    for (char c : msg.method) {
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '-' || c == '_')) {
            say(why, "request %ld: method name has a character outside [A-Za-z0-9_-]",
                long(msg.request_id));
            return Reject::kRequest;
        }
    }
    if (msg.if_busy != memtirl::learn_request_t::IF_BUSY_QUEUE &&
        msg.if_busy != memtirl::learn_request_t::IF_BUSY_CANCEL_RUNNING) {
        say(why, "request %ld: if_busy %ld is neither QUEUE nor CANCEL_RUNNING",
            long(msg.request_id), long(msg.if_busy));
        return Reject::kRequest;
    }
    if (msg.max_clusters < 0 || msg.max_clusters > memtirl::learned_model_t::MAX_BEHAVIOURS) {
        say(why, "request %ld: max_clusters %ld outside 0..%ld", long(msg.request_id),
            long(msg.max_clusters), long(memtirl::learned_model_t::MAX_BEHAVIOURS));
        return Reject::kRequest;
    }
    if (msg.max_iterations < 0 || msg.max_iterations > kMaxRequestIterations) {
        say(why, "request %ld: max_iterations %ld outside 0..%ld", long(msg.request_id),
            long(msg.max_iterations), long(kMaxRequestIterations));
        return Reject::kRequest;
    }
    if (msg.incremental < memtirl::learn_request_t::INCREMENTAL_KEEP ||
        msg.incremental > memtirl::learn_request_t::INCREMENTAL_OFF) {
        say(why, "request %ld: incremental %ld is not KEEP, ON or OFF", long(msg.request_id),
            long(msg.incremental));
        return Reject::kRequest;
    }
    if (msg.incremental_every < 0 || msg.incremental_every > kMaxIncrementalEvery ||
        msg.incremental_seconds < 0 || msg.incremental_seconds > kMaxIncrementalSeconds) {
        say(why, "request %ld: incremental_every %ld or incremental_seconds %ld out of range (0..20000, 0..86400)",
            long(msg.request_id), long(msg.incremental_every), long(msg.incremental_seconds));
        return Reject::kRequest;
    }
    if (out) {
        out->incremental = msg.incremental;
        out->incremental_every = msg.incremental_every;
        out->incremental_seconds = msg.incremental_seconds;
        out->request_id = msg.request_id;
        out->method = msg.method;
        out->if_busy = msg.if_busy;
        out->seed = msg.seed;
        out->max_clusters = msg.max_clusters;
        out->max_iterations = msg.max_iterations;
    }
    return Reject::kNone;
}

bool peek_request_id(const uint8_t *data, size_t len, int64_t *request_id)
{
    if (!data || len < 32 || be64(data) != memtirl::learn_request_t::getHash()) return false;
    *request_id = be64(data + 24);
    return true;
}

Reject parse_label(const uint8_t *data, size_t len, Label *out, std::string *why,
                   memtirl_wire_reason_t *wire)
{
    Reject r;
    if (!wire_ok(memtirl_wire_check_demonstration_label_t, data, len, why, wire, &r)) return r;
    memtirl::demonstration_label_t msg;
    if (msg.decode(data, 0, static_cast<int>(len)) != static_cast<int>(len)) {
        say(why, "a DEMONSTRATION_LABEL does not decode (%ld bytes)", long(len));
        return Reject::kDecode;
    }
    if (out) {
        out->demo_id = msg.demo_id;
        out->behaviour = msg.behaviour;
    }
    return Reject::kNone;
}

} // namespace memtirl::daemon
