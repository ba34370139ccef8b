/**
 * @file daemon.hpp
 * @brief memtirl-learner as a library: configuration and the run loop.
 *
 * Threads: the calling thread runs the LCM loop (poll on LCM's fd, a wake
 * pipe fed by the worker, and a signal pipe, with a timeout that is the
 * time to the next status; no busy-waiting). It validates messages, does
 * the store's group commit, queues requests and publishes status and
 * models. One std::thread runs learning; it gets a private copy of the
 * demonstrations, reports progress and its result under a mutex, wakes
 * the loop through the pipe, and stops early when the cancel flag is set.
 * docs/learner-daemon.md describes channels, store format and behaviour.
 */
#ifndef MEMTIRL_DAEMON_DAEMON_HPP
#define MEMTIRL_DAEMON_DAEMON_HPP

#include <cstddef>
#include <cstdint>
#include <string>
#include "memtirl/proc/exit.h"

namespace memtirl::daemon {

struct DaemonConfig {
    std::string lcm_url;          ///< empty: $LCM_DEFAULT_URL, else LCM's default
    size_t recv_buf_size = 4u << 20; ///< added to a udpm URL that sets none; 0 = leave the URL alone
    std::string store_dir;        ///< empty: memory only (nothing survives a restart)
    double status_hz = 1.0;
    double progress_hz = 5.0;     ///< extra LEARNER_STATUS while learning, at most this often
    std::string experts_path;     ///< true expert weights for the ILE (domain/behaviours.h format)
    bool evaluate_labels = false; ///< subscribe DEMONSTRATION_LABEL, for the ILE only
    std::string mdp_path;         ///< empty: the onion MDP; else a memtirl-mdp JSON file (docs/mdp.md)
    int start_mode = -1;          ///< om_start_mode of the onion MDP (ILE states); -1 = OM_START_DEFAULT
    int steps = 50;               ///< horizon of the learner's MDP
    std::string failures_path;    ///< per-action failure probabilities (om_params_read); empty: the paper's 0.05
    bool steps_given = false;     ///< --steps given: replaces the horizon of an --mdp file
    size_t max_demos = 20000;     ///< demonstrations held at most (learned_model_t.MAX_DEMOS)
    uint64_t max_store_bytes = 256ull << 20; ///< demonstrations refused once DIR/store.log would exceed this; 0 = no limit
    long max_demos_per_sender = -1; ///< demonstrations held per sender at most; -1 = max_demos / 2, 0 = no share
    double sender_rate = 2000;    ///< demonstrations per second per sender (token bucket); 0 = no limit
    double sender_burst = 4000;   ///< bucket size
    size_t max_senders = 1024;    ///< token buckets at most (bounded memory)
    size_t max_queue = 8;         ///< queued learn requests at most
    size_t max_batch = 4096;      ///< messages handled per group commit at most
    size_t lcm_queue = 10000;     ///< LCM queue capacity of DEMONSTRATION (messages waiting for the loop)
    double republish_s = 0.0;     ///< re-publish the last model this often; 0 = at start and after learning only
    bool verbose = false;
    std::string key_file;         ///< bus key (empty: $MEMTIRL_KEY_FILE); see docs/security.md
    bool no_auth = false;         ///< neither sign nor verify (lcm-spy-only debugging)
    bool multi_host = false;      ///< allow ttl > 0 and datagrams from other hosts
    // Incremental mode (docs/learner-daemon.md, "Incremental mode"); a
    // LEARN_REQUEST with INCREMENTAL_ON turns it on as well.
    bool incremental = false;     ///< on from the start, with incremental_method
    int incremental_every = 16;   ///< an update after this many new demonstrations
    int incremental_seconds = 0;  ///< or this long after the last one with any new; 0 = never by time
    std::string incremental_method = "memtirl";
};

/** Exit codes of memtirl-learner (also in --help), from the project's one
 *  table (memtirl/proc/exit.h, README.md "Exit codes"). */
enum ExitCode {
    kExitOk = MT_EXIT_OK,              ///< SIGINT/SIGTERM, clean shutdown
    kExitUsage = MT_EXIT_USAGE,        ///< bad command line
    kExitStore = MT_EXIT_DATAERR,      ///< the store file is not a store and cannot be repaired
    kExitData = MT_EXIT_DATAERR,       ///< the --mdp file is malformed
    kExitNoInput = MT_EXIT_NOINPUT,    ///< the --experts or --mdp file cannot be read
    kExitStoreIo = MT_EXIT_IOERR,      ///< the store cannot be created, read or written
    kExitLcm = MT_EXIT_UNAVAILABLE,    ///< LCM could not be created or its UDP port bound
    kExitSoftware = MT_EXIT_SOFTWARE,  ///< the learner's MDP could not be built
    kExitSystem = MT_EXIT_OSERR,       ///< a pipe or the signal handlers could not be set up
    kExitConfig = MT_EXIT_CONFIG,      ///< the --experts or --failure-probs file is invalid, or the --mdp problem exceeds the messages' bounds
};

/** Runs the daemon until SIGINT/SIGTERM (installed here). Returns an ExitCode. */
int run_daemon(const DaemonConfig &config);

/** Adds recv_buf_size=@p bytes to a udpm:// URL that has no recv_buf_size. */
std::string with_recv_buf(const std::string &url, size_t bytes);

} // namespace memtirl::daemon
#endif
