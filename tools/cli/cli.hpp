// Private to the `memtirl` client: what its subcommands share (exit codes,
// the LCM URL, bus options, the receive gate, status printing helpers).
#ifndef MEMTIRL_CLI_CLI_HPP
#define MEMTIRL_CLI_CLI_HPP

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include <getopt.h>

#include <lcm/lcm-cpp.hpp>

#include "memtirl/bus_lcm.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/proc.h"
#include "memtirl/wire_check.h"

namespace memtirl_cli {

// From the project's one table (memtirl/proc/exit.h, README.md "Exit codes").
enum Exit {
    kOk = MT_EXIT_OK,
    kFailed = MT_EXIT_NEGATIVE,
    kUsage = MT_EXIT_USAGE,
    kLcm = MT_EXIT_UNAVAILABLE,
    kIo = MT_EXIT_IOERR,
    kTimedOut = MT_EXIT_TEMPFAIL,
};

constexpr const char *kProg = "memtirl";

using Clock = std::chrono::steady_clock;

/** The whole client's usage text (every subcommand's --help prints it). */
void usage(FILE *out);

/** @p given, or $LCM_DEFAULT_URL, with a receive buffer large enough for models. */
std::string lcm_url(const std::string &given);

/** The bus options of every subcommand. */
struct BusOptions {
    std::string key_file;
    bool no_auth = false;
    bool multi_host = false;
    /** Handles --key-file, --no-auth, --multi-host; false if @p c is none of them. */
    bool take(int c, const char *arg);
    static constexpr int kKeyOpt = 1000, kNoAuthOpt = 1001, kMultiOpt = 1002;
    /** The auth object, or null after printing why (the URL check included); *code is then the exit code. */
    memtirl::BusAuthPtr open(const std::string &url, int *code) const;
    /** Local-only filter once subscribed; false after printing why. */
    bool local_only(const std::string &url, memtirl_bus_local_t *loc) const;
};
#define MEMTIRL_CLI_BUS_OPTS                                                   \
    {"key-file", required_argument, nullptr, memtirl_cli::BusOptions::kKeyOpt}, \
        {"no-auth", no_argument, nullptr, memtirl_cli::BusOptions::kNoAuthOpt}, \
        {"multi-host", no_argument, nullptr, memtirl_cli::BusOptions::kMultiOpt}

/** True if @p lcm works; otherwise prints why (naming @p full_url) and returns false: exit kLcm. */
bool lcm_ready(lcm::LCM &lcm, const std::string &full_url);

void print_bus(const char *who, int64_t accepted, int64_t unsigned_msgs, int64_t bad_mac, int64_t replayed,
               int64_t unknown_version, int64_t local_dropped);

inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

inline int64_t wall_utime() { return mt_wall_us(); }

/** Waits up to @p ms for LCM traffic and handles what is ready. False on error. */
bool pump(lcm::LCM &lcm, int ms);

/**
 * The CLI's one receive gate: bytes reach a generated decoder only after the
 * type's generated wire check (LCM 1.3.1's C++ decoder of a forged string
 * length reads far past the buffer). Refusals are counted by reason.
 */
struct Gate {
    int64_t rejected[MEMTIRL_WIRE_NUM_COUNTERS] = {};
    int64_t total = 0;
    std::string last;

    template <class T>
    bool accept(const char *channel, const lcm::ReceiveBuffer *rbuf, memtirl_wire_check_fn check, T *out)
    {
        memtirl_wire_error_t err;
        const auto r = check(static_cast<const uint8_t *>(rbuf->data), rbuf->data_size, &err);
        if (r != MEMTIRL_WIRE_OK) {
            memtirl_wire_count(rejected, r);
            ++total;
            last = std::string(channel) + ": " + err.message;
            return false;
        }
        return out->decode(rbuf->data, 0, int(rbuf->data_size)) == int(rbuf->data_size);
    }

    /** One line on stderr when anything was refused. */
    void report() const;
};

const char *status_state_name(int s);

/** The change of a model against its parent (learned_model_t and learner_status_t share the fields). */
void print_lineage(const char *indent, int update, int64_t parent, int added, int moved, double dw, int states,
                   int b_added, int b_removed);

/** argv[0] is "learn"; returns the process exit code. */
int cmd_learn(int argc, char **argv);
/** argv[0] is "status"; returns the process exit code. */
int cmd_status(int argc, char **argv);

} // namespace memtirl_cli

#endif
