// `memtirl status`: listen for a window and print every process's latest status.
#include "cli.hpp"

#include <algorithm>
#include <optional>

#include "memtirl/executor_status_t.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/sim_status_t.hpp"

namespace memtirl_cli {
namespace {

/** " wire rejected: short 0 fingerprint 0 ..." for a status type's wire_rejected[]. */
std::string wire_counters(const int64_t *c)
{
    std::string s = "  wire rejected:";
    for (int i = 0; i < MEMTIRL_WIRE_NUM_COUNTERS; ++i)
        s += std::string(" ") + memtirl_wire_reason_name(static_cast<memtirl_wire_reason_t>(i + 1)) + " " +
             std::to_string(c[i]);
    return s + "\n";
}

/** Incremental mode and the last model's change, from LEARNER_STATUS. */
void print_incremental(const memtirl::learner_status_t &s)
{
    if (s.incremental)
        std::printf("  incremental: on, every %d new demonstrations%s%s; %d new since the last model, "
                    "%lld updates\n", s.incremental_every, s.incremental_seconds > 0 ? " or " : "",
                    s.incremental_seconds > 0 ? (std::to_string(s.incremental_seconds) + " s").c_str() : "",
                    s.demos_since_model, (long long)s.incremental_updates);
    else
        std::printf("  incremental: off; %d demonstrations new since the last model\n", s.demos_since_model);
    if (s.last_model_id > 0)
        print_lineage("  last model: ", s.last_update, s.parent_model_id, s.demos_added, s.demos_moved,
                      s.max_weight_change, s.policy_states_changed, s.behaviours_added, s.behaviours_removed);
}

/** The latest learner_status_t, sent @p age seconds ago. */
void print_learner(const memtirl::learner_status_t &s, double age)
{
    std::printf("LEARNER_STATUS (%.1f s ago): %s, up %.0f s, request %lld %s it %d obj %.6g "
                "|g| %.3e clusters %d progress %.0f%%, %d queued\n"
                "  demonstrations held %d, accepted %lld, duplicates %lld; models published %lld, last %lld\n"
                "  rejected: decode %lld range %lld inadmissible %lld length %lld nonfinite %lld "
                "size %lld request %lld\n",
                age, status_state_name(s.state), s.uptime, (long long)s.request_id,
                s.method.c_str(), s.iteration, s.objective, s.gradient_norm, s.clusters,
                s.progress * 100, s.queued_requests, s.demonstrations_held,
                (long long)s.demonstrations_accepted, (long long)s.duplicates_ignored,
                (long long)s.models_published, (long long)s.last_model_id,
                (long long)s.rejected_decode, (long long)s.rejected_range,
                (long long)s.rejected_inadmissible, (long long)s.rejected_length,
                (long long)s.rejected_nonfinite, (long long)s.rejected_size,
                (long long)s.rejected_request);
    std::fputs(wire_counters(s.wire_rejected).c_str(), stdout);
    static const char *const kStore[] = {"ok", "DEGRADED", "FAILING", "memory only"};
    std::printf("  store %s, %lld bytes, lost %lld records (%lld bytes saved aside), cut %lld bytes; "
                "refused: disk %lld full %lld sender-share %lld rate %lld; models not stored %lld; "
                "%d senders\n",
                s.store_state >= 0 && s.store_state <= 3 ? kStore[s.store_state] : "?",
                (long long)s.store_bytes, (long long)s.store_lost_records,
                (long long)s.store_damaged_bytes, (long long)s.store_cut_bytes,
                (long long)s.refused_disk, (long long)s.refused_full,
                (long long)s.refused_sender_full, (long long)s.refused_rate,
                (long long)s.models_not_stored, s.senders_tracked);
    print_bus("", s.auth_accepted, s.auth_unsigned, s.auth_bad_mac, s.auth_replayed, s.auth_unknown_version, s.local_only_dropped);
    print_incremental(s);
    if (!s.last_error.empty()) std::printf("  last error: %s\n", s.last_error.c_str());
}

/** The latest sim_status_t, sent @p age seconds ago. */
void print_sim(const memtirl::sim_status_t &s, double age)
{
    std::printf("SIM_STATUS (%.1f s ago): run %lld seed %lld, up %.0f s, sim time %.1f s, "
                "real-time factor %.2f, speed %.2f%s, batch %d\n"
                "  commands %lld (rejected %lld), actions ok %lld failed %lld, batches %lld, "
                "octomap updates %lld\n",
                age, (long long)s.run_id, (long long)s.seed, s.uptime, s.sim_time,
                s.real_time_factor, s.speed, s.paused ? " (paused)" : "", s.batch_id,
                (long long)s.commands_received, (long long)s.commands_rejected,
                (long long)s.actions_succeeded, (long long)s.actions_failed,
                (long long)s.batches_completed, (long long)s.octomap_updates);
    std::fputs(wire_counters(s.wire_rejected).c_str(), stdout);
    print_bus("", s.auth_accepted, s.auth_unsigned, s.auth_bad_mac, s.auth_replayed, s.auth_unknown_version, s.local_only_dropped);
    if (!s.last_error.empty()) std::printf("  last error: %s\n", s.last_error.c_str());
}

/** The latest executor_status_t, sent @p age seconds ago. */
void print_executor(const memtirl::executor_status_t &s, double age)
{
    static const char *modes[] = {"expert", "evaluate"};
    static const char *states[] = {"waiting", "running", "done", "error"};
    std::printf("EXECUTOR_STATUS (%.1f s ago): %s, %s, up %.0f s, model %lld behaviour %d, "
                "episode %d/%d, steps %lld\n"
                "  commands %lld, timed out %lld, failed %lld, retries %lld, inadmissible %lld, "
                "vanished %lld, sim restarts %lld, demonstrations %lld, models rejected %lld\n",
                age, (s.mode >= 0 && s.mode < 2) ? modes[s.mode] : "?",
                (s.state >= 0 && s.state < 4) ? states[s.state] : "?", s.uptime,
                (long long)s.model_id, s.behaviour, s.episode, s.episodes_total,
                (long long)s.steps, (long long)s.commands_sent, (long long)s.results_timed_out,
                (long long)s.results_failed, (long long)s.retries,
                (long long)s.inadmissible_actions, (long long)s.onions_vanished,
                (long long)s.sim_restarts, (long long)s.demonstrations_published,
                (long long)s.models_rejected);
    std::fputs(wire_counters(s.wire_rejected).c_str(), stdout);
    print_bus("", s.auth_accepted, s.auth_unsigned, s.auth_bad_mac, s.auth_replayed, s.auth_unknown_version, s.local_only_dropped);
    if (!s.last_error.empty()) std::printf("  last error: %s\n", s.last_error.c_str());
}

struct StatusWatcher {
    std::optional<memtirl::learner_status_t> learner;
    std::optional<memtirl::sim_status_t> sim;
    std::optional<memtirl::executor_status_t> executor;
    Gate gate;
    static void learner_cb(const lcm::ReceiveBuffer *r, const std::string &, StatusWatcher *w)
    {
        memtirl::learner_status_t m;
        if (w->gate.accept("LEARNER_STATUS", r, memtirl_wire_check_learner_status_t, &m)) w->learner = m;
    }
    static void sim_cb(const lcm::ReceiveBuffer *r, const std::string &, StatusWatcher *w)
    {
        memtirl::sim_status_t m;
        if (w->gate.accept("SIM_STATUS", r, memtirl_wire_check_sim_status_t, &m)) w->sim = m;
    }
    static void executor_cb(const lcm::ReceiveBuffer *r, const std::string &, StatusWatcher *w)
    {
        memtirl::executor_status_t m;
        if (w->gate.accept("EXECUTOR_STATUS", r, memtirl_wire_check_executor_status_t, &m)) w->executor = m;
    }
};

} // namespace

int cmd_status(int argc, char **argv)
{
    std::string url;
    double window = 2.5;
    BusOptions bus;
    static const struct option opts[] = {{"window", required_argument, nullptr, 'w'},
                                         {"lcm-url", required_argument, nullptr, 'u'},
                                         MEMTIRL_CLI_BUS_OPTS,
                                         {"help", no_argument, nullptr, 'h'},
                                         {nullptr, 0, nullptr, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        switch (c) {
        case 'w':
            if (mt_opt_double(kProg, "--window", optarg, 0, 1e6, MT_PARSE_LO_OPEN, &window) != 0)
                return kUsage;
            break;
        case 'u': url = optarg; break;
        case 'h': usage(stdout); return kOk;
        default:
            if (bus.take(c, optarg)) break;
            usage(stderr);
            return kUsage;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "memtirl status: unexpected argument '%s'\n", argv[optind]);
        return kUsage;
    }
    const std::string full_url = lcm_url(url);
    int bus_code = 0;
    memtirl::BusAuthPtr auth = bus.open(full_url, &bus_code);
    if (!auth) return bus_code;
    lcm::LCM lcm(full_url);
    if (!lcm_ready(lcm, full_url)) return kLcm;
    StatusWatcher w;
    memtirl::BusSubscription<StatusWatcher> s1(auth.get(), lcm, "LEARNER_STATUS", &StatusWatcher::learner_cb, &w);
    memtirl::BusSubscription<StatusWatcher> s2(auth.get(), lcm, "SIM_STATUS", &StatusWatcher::sim_cb, &w);
    memtirl::BusSubscription<StatusWatcher> s3(auth.get(), lcm, "EXECUTOR_STATUS", &StatusWatcher::executor_cb, &w);
    memtirl_bus_local_t local;
    if (!bus.local_only(full_url, &local)) return kLcm;
    const auto t0 = Clock::now();
    while (since(t0) < window) {
        int ms = int((window - since(t0)) * 1000) + 1;
        if (!pump(lcm, std::min(ms, 200))) return kIo;
    }
    const double now = double(wall_utime());
    auto age = [&](int64_t utime) { return (now - double(utime)) / 1e6; };
    if (w.learner) print_learner(*w.learner, age(w.learner->utime));
    else std::printf("LEARNER_STATUS: not heard in %.1f s\n", window);
    if (w.sim) print_sim(*w.sim, age(w.sim->utime));
    else std::printf("SIM_STATUS: not heard in %.1f s\n", window);
    if (w.executor) print_executor(*w.executor, age(w.executor->utime));
    else std::printf("EXECUTOR_STATUS: not heard in %.1f s\n", window);
    w.gate.report();
    return (w.learner || w.sim || w.executor) ? kOk : kFailed;
}

} // namespace memtirl_cli
