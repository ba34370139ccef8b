/**
 * @file validate.hpp
 * @brief Parsing and validation of the messages the learner daemon receives.
 *
 * Every buffer first passes the generated wire check (memtirl/wire_check.h):
 * layout, fingerprint, size fields against their maxima, strings, trailing
 * bytes. Only then is it read (DEMONSTRATION by hand, the others by the
 * generated decoders, which can no longer over-read or over-allocate), and
 * the semantic checks here follow: ranges, admissibility, known values.
 */
#ifndef MEMTIRL_DAEMON_VALIDATE_HPP
#define MEMTIRL_DAEMON_VALIDATE_HPP

#include <cstddef>
#include <cstdint>
#include <string>

#include "memtirl/daemon/store.hpp"
#include "memtirl/wire_check.h"

namespace memtirl::daemon {

/** Why a message was dropped; each reason has a LEARNER_STATUS counter. */
enum class Reject {
    kNone = 0,
    kDecode,       ///< not an encoding of the type (short, bad fingerprint, trailing bytes)
    kRange,        ///< mdp_num_states differs from the MDP, or a state/action index is out of range
    kInadmissible, ///< an action not admissible in its state, or a transition of probability 0
    kLength,       ///< num_actions outside 1..MAX_STEPS, or num_states != num_actions + 1
    kNonfinite,    ///< NaN or Inf (no input field is floating point; used for learning results)
    kSize,         ///< larger than the largest valid encoding
    kRequest,      ///< a LEARN_REQUEST that is malformed or asks for something unknown
};
const char *reject_name(Reject r);

/**
 * The coarse counter a wire-check failure also goes to: size_field and
 * oversize are kSize (beyond a documented maximum), the rest kDecode.
 */
Reject reject_of_wire(memtirl_wire_reason_t r);

/**
 * Runs @p check over one received buffer. Returns MEMTIRL_WIRE_OK, or the
 * reason with the generated message (naming the field and byte) in @p why.
 */
memtirl_wire_reason_t wire_check(memtirl_wire_check_fn check, const uint8_t *data, size_t len,
                                 std::string *why);

/** Largest valid DEMONSTRATION encoding: MAX_STEPS actions and MAX_STEPS+1 states. */
size_t max_demonstration_bytes();

/**
 * Parses and checks one encoded demonstration_t against the learner's MDP:
 * the onion MDP (domain's om_trajectory_check) when @p mdp is null, else
 * @p mdp (memtirl-learner --mdp): state count, index ranges, admissible
 * actions and transitions of non-zero probability. On success fills @p out
 * and returns kNone; otherwise returns the reason and writes a one-line
 * explanation into @p why (if not null). A wire-check failure is also
 * reported in @p wire (if not null; MEMTIRL_WIRE_OK otherwise).
 */
Reject parse_demonstration(const uint8_t *data, size_t len, Demo *out, std::string *why,
                           memtirl_wire_reason_t *wire = nullptr,
                           const learner::TabularMdp *mdp = nullptr);

/** Longest method name accepted (learn_request_t.MAX_METHOD, enforced by the wire check). */
constexpr size_t kMaxMethodName = MEMTIRL_WIRE_MAX_STRING_learn_request_t_method;
/** Upper bound on max_iterations a request may ask for. */
constexpr int32_t kMaxRequestIterations = 1000000;
/** Bounds of a request's incremental_every and incremental_seconds. */
constexpr int32_t kMaxIncrementalEvery = 20000;
constexpr int32_t kMaxIncrementalSeconds = 86400;

/** A decoded and checked LEARN_REQUEST. */
struct Request {
    int64_t request_id = 0;
    std::string method;
    int8_t if_busy = 0;
    int64_t seed = 0;
    int32_t max_clusters = 0;
    int32_t max_iterations = 0;
    int8_t incremental = 0;          ///< learn_request_t.INCREMENTAL_*
    int32_t incremental_every = 0;   ///< 0 = the daemon's --incremental-every
    int32_t incremental_seconds = 0; ///< 0 = the daemon's --incremental-seconds
    bool automatic = false;          ///< made by the daemon's incremental mode, never received
};

/**
 * Decodes a learn_request_t and checks it: size, if_busy value, method name
 * (non-empty, printable, short; whether it is known is the daemon's
 * business), max_clusters in 0..MAX_BEHAVIOURS, max_iterations in
 * 0..kMaxRequestIterations. Returns kNone, or kSize/kDecode/kRequest; a
 * wire-check failure is also reported in @p wire.
 */
Reject parse_request(const uint8_t *data, size_t len, Request *out, std::string *why,
                     memtirl_wire_reason_t *wire = nullptr);

/**
 * The request_id of a LEARN_REQUEST that failed its checks, when its first
 * 32 bytes are there and the fingerprint is right (request_id is at a fixed
 * offset), so that even a malformed request gets an answer.
 */
bool peek_request_id(const uint8_t *data, size_t len, int64_t *request_id);

/** A decoded and checked DEMONSTRATION_LABEL. */
struct Label {
    int64_t demo_id = 0;
    int32_t behaviour = -1;
};
/** Wire check, then decode; kDecode/kSize on failure (range checks are the daemon's). */
Reject parse_label(const uint8_t *data, size_t len, Label *out, std::string *why,
                   memtirl_wire_reason_t *wire = nullptr);

} // namespace memtirl::daemon
#endif
