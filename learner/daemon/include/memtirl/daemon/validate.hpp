/**
 * @file validate.hpp
 * @brief Parsing and validation of the messages the learner daemon receives.
 *
 * DEMONSTRATION is parsed by hand rather than by the generated decoder, so
 * that a hostile length field can never make us allocate: lengths are
 * checked against the buffer and MAX_STEPS before anything is read.
 */
#ifndef MEMTIRL_DAEMON_VALIDATE_HPP
#define MEMTIRL_DAEMON_VALIDATE_HPP

#include <cstddef>
#include <cstdint>
#include <string>

#include "memtirl/daemon/store.hpp"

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

/** Largest valid DEMONSTRATION encoding: MAX_STEPS actions and MAX_STEPS+1 states. */
size_t max_demonstration_bytes();

/**
 * Parses and checks one encoded demonstration_t against the onion MDP
 * (domain's om_trajectory_check). On success fills @p out and returns
 * kNone; otherwise returns the reason and writes a one-line explanation
 * into @p why (if not null).
 */
Reject parse_demonstration(const uint8_t *data, size_t len, Demo *out, std::string *why);

/** Largest LEARN_REQUEST encoding accepted (method names are short). */
constexpr size_t kMaxRequestBytes = 512;
/** Longest method name accepted. */
constexpr size_t kMaxMethodName = 32;
/** Upper bound on max_iterations a request may ask for. */
constexpr int32_t kMaxRequestIterations = 1000000;

/** A decoded and checked LEARN_REQUEST. */
struct Request {
    int64_t request_id = 0;
    std::string method;
    int8_t if_busy = 0;
    int64_t seed = 0;
    int32_t max_clusters = 0;
    int32_t max_iterations = 0;
};

/**
 * Decodes a learn_request_t and checks it: size, if_busy value, method name
 * (non-empty, printable, short; whether it is known is the daemon's
 * business), max_clusters in 0..MAX_BEHAVIOURS, max_iterations in
 * 0..kMaxRequestIterations. Returns kNone, or kSize/kDecode/kRequest.
 */
Reject parse_request(const uint8_t *data, size_t len, Request *out, std::string *why);

} // namespace memtirl::daemon
#endif
