// `memtirl learn`: send a LEARN_REQUEST and, with --wait, follow the run and
// print the model that answers it.
#include "cli.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#include <unistd.h>

#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/onion_mdp.h"

namespace memtirl_cli {
namespace {

// The learner refuses longer method names (learner/daemon validate.hpp,
// kMaxMethodName); refusing them here answers at once instead of waiting.
constexpr size_t kMaxMethodName = 32;

/** --incremental on|off into learn_request_t.INCREMENTAL_*; false (with a message) otherwise. */
bool parse_incremental(const char *option, const char *v, int *out)
{
    if (!std::strcmp(v, "on")) *out = memtirl::learn_request_t::INCREMENTAL_ON;
    else if (!std::strcmp(v, "off")) *out = memtirl::learn_request_t::INCREMENTAL_OFF;
    else {
        std::fprintf(stderr, "memtirl: %s: '%s' is neither on nor off\n", option, v);
        return false;
    }
    return true;
}

const char *model_status_name(int s)
{
    switch (s) {
    case memtirl::learned_model_t::STATUS_OK: return "OK";
    case memtirl::learned_model_t::STATUS_FAILED: return "FAILED";
    case memtirl::learned_model_t::STATUS_CANCELLED: return "CANCELLED";
    }
    return "?";
}

/** States reachable from the support of @p start under a deterministic policy table. */
std::vector<int> reachable(const std::vector<int8_t> &policy, const double *start)
{
    std::vector<char> seen(OM_NUM_STATES, 0);
    std::vector<int> order, stack;
    for (int s = 0; s < OM_NUM_STATES; ++s)
        if (start[s] > 0) {
            seen[size_t(s)] = 1;
            stack.push_back(s);
        }
    while (!stack.empty()) {
        int s = stack.back();
        stack.pop_back();
        order.push_back(s);
        if (size_t(s) >= policy.size() || policy[size_t(s)] < 0) continue;
        om_outcome_t out[OM_MAX_OUTCOMES];
        int n = om_transition(s, policy[size_t(s)], out);
        for (int k = 0; k < n; ++k)
            if (out[k].prob > 0 && !seen[size_t(out[k].next_state)]) {
                seen[size_t(out[k].next_state)] = 1;
                stack.push_back(out[k].next_state);
            }
    }
    std::sort(order.begin(), order.end());
    return order;
}

/** One behaviour of a model: weights, and the policy on the states reachable from @p start. */
void print_behaviour(const memtirl::learned_behaviour_t &b, int summary_start, const double *start)
{
    std::printf("\n%s: %d demonstrations, mixture weight %.3f\n", b.name.c_str(), b.num_assigned,
                b.mixture_weight);
    std::printf("  weights:");
    for (int k = 0; k < b.num_features; ++k) {
        const char *fname = b.num_features == OM_NUM_FEATURES ? om_feature_name(k) : nullptr;
        if (fname) std::printf(" %s=%.4f", fname, b.weights[size_t(k)]);
        else std::printf(" w%d=%.4f", k, b.weights[size_t(k)]);
    }
    std::printf("\n");
    if (b.num_states != OM_NUM_STATES) {
        std::printf("  policy over %d states (not the onion MDP; no summary)\n", b.num_states);
        return;
    }
    auto states = reachable(b.policy, start);
    std::printf("  policy on the %zu states reachable from the %s start:\n", states.size(),
                om_start_mode_name(summary_start));
    for (int s : states) {
        char name[128];
        om_state_name(s, name, sizeof name);
        const int a = b.policy[size_t(s)];
        std::printf("    %-62s -> %s\n", name, a >= 0 ? om_action_name(a) : "(none)");
    }
}

void print_model(const memtirl::learned_model_t &m, int summary_start)
{
    std::printf("model %lld (method %s, request %lld): %s", (long long)m.model_id, m.method.c_str(),
                (long long)m.request_id, model_status_name(m.status));
    if (m.status != memtirl::learned_model_t::STATUS_OK) {
        std::printf(": %s\n", m.error.c_str());
        return;
    }
    std::printf(", %d behaviour%s, %d demonstrations, %d iterations, %.3f s, objective %.6g\n",
                m.num_behaviours, m.num_behaviours == 1 ? "" : "s", m.num_demos, m.iterations,
                m.seconds, m.objective);
    if (m.has_ile) std::printf("ILE %.6g (%.3f%% of |V*|)\n", m.ile, m.ile_pct);
    print_lineage("", m.update, m.parent_model_id, m.demos_added, m.demos_moved, m.max_weight_change,
                  m.policy_states_changed, m.behaviours_added, m.behaviours_removed);
    double start[OM_NUM_STATES];
    om_start_distribution(summary_start, start);
    for (int d = 0; d < m.num_behaviours; ++d) print_behaviour(m.behaviours[size_t(d)], summary_start, start);
}

struct LearnWatcher {
    int64_t request_id = 0;
    std::optional<memtirl::learner_status_t> status;
    bool status_new = false;
    std::optional<memtirl::learned_model_t> model;

    Gate gate;

    // Plain functions, not member subscriptions: LCM's pointer-to-member
    // dispatch breaks under GCC's -fsanitize=vptr. Raw subscriptions, so
    // that the gate runs before any decoder.
    static void status_cb(const lcm::ReceiveBuffer *r, const std::string &, LearnWatcher *w)
    {
        memtirl::learner_status_t m;
        if (!w->gate.accept("LEARNER_STATUS", r, memtirl_wire_check_learner_status_t, &m)) return;
        w->status = m;
        w->status_new = true;
    }
    static void model_cb(const lcm::ReceiveBuffer *r, const std::string &, LearnWatcher *w)
    {
        memtirl::learned_model_t m;
        if (!w->gate.accept("LEARNED_MODEL", r, memtirl_wire_check_learned_model_t, &m)) return;
        if (m.request_id == w->request_id) w->model = m;
    }
};

/** Everything `memtirl learn` is told on its command line. */
struct LearnOptions {
    std::string method, url;
    bool wait = false, cancel = false;
    int64_t seed = 1;
    int clusters = 0, iterations = 0;
    double timeout = 600;
    int summary_start = OM_START_DEFAULT;
    BusOptions bus;
    int incremental = memtirl::learn_request_t::INCREMENTAL_KEEP, every = 0, every_s = 0;
};

/** Reads the options into @p o: -1 to go on, otherwise the exit code (the message is printed). */
int parse_learn_options(int argc, char **argv, LearnOptions &o)
{
    enum { kMethod = 256, kWait, kSeed, kClusters, kIter, kCancel, kTimeoutOpt, kUrl, kSummary, kIncr, kEvery,
           kEverySeconds };
    static const struct option opts[] = {
        {"method", required_argument, nullptr, kMethod},
        {"wait", no_argument, nullptr, kWait},
        {"seed", required_argument, nullptr, kSeed},
        {"max-clusters", required_argument, nullptr, kClusters},
        {"max-iterations", required_argument, nullptr, kIter},
        {"cancel-running", no_argument, nullptr, kCancel},
        {"timeout", required_argument, nullptr, kTimeoutOpt},
        {"lcm-url", required_argument, nullptr, kUrl},
        {"summary-start", required_argument, nullptr, kSummary},
        {"incremental", required_argument, nullptr, kIncr},
        {"incremental-every", required_argument, nullptr, kEvery},
        {"incremental-seconds", required_argument, nullptr, kEverySeconds},
        MEMTIRL_CLI_BUS_OPTS,
        {"help", no_argument, nullptr, 'h'},
        {nullptr, 0, nullptr, 0}};
    int c, li = -1;
    while ((c = getopt_long(argc, argv, "h", opts, &li)) != -1) {
        const std::string name = std::string("--") + (li >= 0 ? opts[li].name : "?");
        const char *n = name.c_str(), *v = optarg;
        li = -1;
        bool ok = true;
        switch (c) {
        case kMethod: o.method = v; break;
        case kWait: o.wait = true; break;
        case kSeed: ok = !mt_opt_int64(kProg, n, v, INT64_MIN, INT64_MAX, &o.seed); break;
        case kClusters: ok = !mt_opt_int(kProg, n, v, 0, memtirl::learned_model_t::MAX_BEHAVIOURS, &o.clusters); break;
        case kIter: ok = !mt_opt_int(kProg, n, v, 0, 1000000, &o.iterations); break;
        case kCancel: o.cancel = true; break;
        case kTimeoutOpt: ok = !mt_opt_double(kProg, n, v, 0, 1e6, MT_PARSE_LO_OPEN, &o.timeout); break;
        case kUrl: o.url = v; break;
        case kSummary:
            o.summary_start = om_start_mode_from_name(v);
            ok = o.summary_start >= 0;
            if (!ok)
                std::fprintf(stderr, "memtirl: %s: '%s' is not single, conveyor-empty-list, conveyor or uniform\n", n, v);
            break;
        case kIncr: ok = parse_incremental(n, v, &o.incremental); break;
        case kEvery: ok = !mt_opt_int(kProg, n, v, 0, 20000, &o.every); break;
        case kEverySeconds: ok = !mt_opt_int(kProg, n, v, 0, 86400, &o.every_s); break;
        case 'h': usage(stdout); return kOk;
        default:
            if (o.bus.take(c, optarg)) break;
            usage(stderr);
            return kUsage;
        }
        if (!ok) return kUsage; // the message is printed
    }
    if (optind < argc) {
        std::fprintf(stderr, "memtirl learn: unexpected argument '%s'\n", argv[optind]);
        return kUsage;
    }
    return -1;
}

/** False (with a message) if --method is missing or one the learner would refuse. */
bool method_ok(const std::string &method)
{
    if (method.empty()) {
        std::fprintf(stderr, "memtirl learn: --method is required\n");
        return false;
    }
    const bool ok = method.size() <= kMaxMethodName &&
                    std::all_of(method.begin(), method.end(), [](char ch) {
                        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
                    });
    if (!ok)
        std::fprintf(stderr, "memtirl learn: --method '%s': at most %zu characters of [A-Za-z0-9_-] "
                     "(the learner would refuse it)\n", method.c_str(), kMaxMethodName);
    return ok;
}

memtirl::learn_request_t make_request(const LearnOptions &o, int64_t request_id)
{
    memtirl::learn_request_t req;
    req.utime = wall_utime();
    req.seq = 0;
    req.request_id = request_id;
    req.method = o.method;
    req.if_busy = o.cancel ? memtirl::learn_request_t::IF_BUSY_CANCEL_RUNNING
                           : memtirl::learn_request_t::IF_BUSY_QUEUE;
    req.seed = o.seed;
    req.max_clusters = int32_t(o.clusters);
    req.max_iterations = int32_t(o.iterations);
    req.incremental = int8_t(o.incremental);
    req.incremental_every = o.every;
    req.incremental_seconds = o.every_s;
    return req;
}

/**
 * Shows a run's LEARNER_STATUS: a progress bar when stdout is a terminal,
 * otherwise plain lines at most once a second (waiting lines every 5 s).
 */
struct Progress {
    const bool tty = isatty(STDOUT_FILENO);
    Clock::time_point last_line = Clock::now() - std::chrono::seconds(10);
    int last_iteration = -1;
    bool bar_shown = false;

    void show(const memtirl::learner_status_t &s, int64_t request_id)
    {
        if (s.request_id != request_id) {
            if (!tty && since(last_line) >= 5.0) {
                std::printf("waiting: learner %s on request %lld, %d queued\n",
                            status_state_name(s.state), (long long)s.request_id, s.queued_requests);
                std::fflush(stdout);
                last_line = Clock::now();
            }
            return;
        }
        if (s.state != memtirl::learner_status_t::STATE_LEARNING) return;
        const double p = std::clamp(s.progress, 0.0, 1.0);
        if (tty) {
            const int width = 30, filled = int(std::lround(p * width));
            std::printf("\r[%s%s] %3.0f%% it %d obj %.5g |g| %.2e clusters %d   ",
                        std::string(size_t(filled), '#').c_str(),
                        std::string(size_t(width - filled), '.').c_str(), p * 100, s.iteration,
                        s.objective, s.gradient_norm, s.clusters);
            std::fflush(stdout);
            bar_shown = true;
        } else if (s.iteration != last_iteration && since(last_line) >= 1.0) {
            std::printf("progress %.0f%% iteration %d objective %.6g gradient %.3e clusters %d\n",
                        p * 100, s.iteration, s.objective, s.gradient_norm, s.clusters);
            std::fflush(stdout);
            last_line = Clock::now();
            last_iteration = s.iteration;
        }
    }
};

/** --wait: follows the run until its model arrives, then prints it; the exit code. */
int follow_run(lcm::LCM &lcm, LearnWatcher &w, const LearnOptions &o)
{
    Progress progress;
    const auto t0 = Clock::now();
    while (!w.model) {
        if (since(t0) > o.timeout) {
            if (progress.bar_shown) std::printf("\n");
            std::fprintf(stderr, "memtirl: no model for request %lld after %.0f s\n",
                         (long long)w.request_id, o.timeout);
            w.gate.report();
            return kTimedOut;
        }
        if (!pump(lcm, 200)) {
            std::fprintf(stderr, "memtirl: LCM receive failed\n");
            return kIo;
        }
        if (!w.status_new || !w.status) continue;
        w.status_new = false;
        progress.show(*w.status, w.request_id);
    }
    if (progress.bar_shown) std::printf("\n");
    w.gate.report();
    print_model(*w.model, o.summary_start);
    return w.model->status == memtirl::learned_model_t::STATUS_OK ? kOk : kFailed;
}

} // namespace

int cmd_learn(int argc, char **argv)
{
    LearnOptions o;
    const int parsed = parse_learn_options(argc, argv, o);
    if (parsed >= 0) return parsed;
    if (!method_ok(o.method)) return kUsage;
    const std::string full_url = lcm_url(o.url);
    int bus_code = 0;
    memtirl::BusAuthPtr auth = o.bus.open(full_url, &bus_code);
    if (!auth) return bus_code;
    lcm::LCM lcm(full_url);
    if (!lcm_ready(lcm, full_url)) return kLcm;
    LearnWatcher w;
    // Unique enough across clients: microseconds since the epoch, never 0.
    w.request_id = wall_utime() ^ (int64_t(getpid()) << 48);
    if (w.request_id <= 0) w.request_id = -w.request_id + 1;
    memtirl::BusSubscription<LearnWatcher> s1(auth.get(), lcm, "LEARNER_STATUS", &LearnWatcher::status_cb, &w);
    memtirl::BusSubscription<LearnWatcher> s2(auth.get(), lcm, "LEARNED_MODEL", &LearnWatcher::model_cb, &w);
    memtirl_bus_local_t local;
    if (!o.bus.local_only(full_url, &local)) return kLcm;

    if (memtirl::bus_publish(auth.get(), lcm, "LEARN_REQUEST", make_request(o, w.request_id)) != 0) {
        std::fprintf(stderr, "memtirl: publishing LEARN_REQUEST failed\n");
        return kIo;
    }
    std::fprintf(stderr, "memtirl: request %lld (%s) sent\n", (long long)w.request_id, o.method.c_str());
    if (!o.wait) return kOk;
    return follow_run(lcm, w, o);
}

} // namespace memtirl_cli
