// memtirl: command-line client of memtirl-learner.
//
//   memtirl learn --method M [--wait] ...   send a LEARN_REQUEST, optionally follow it
//   memtirl status [--window SEC]           print every process's latest status
//
// One thread: LCM's fd is polled with a timeout; handlers only copy the
// latest message, and the loop decides what to print and when to stop.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <getopt.h>
#include <poll.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "memtirl/bus_lcm.hpp"
#include "memtirl/executor_status_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/proc.h"
#include "memtirl/sim_status_t.hpp"
#include "memtirl/wire_check.h"

#include "learn_files.hpp"

namespace {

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
// The learner refuses longer method names (learner/daemon validate.hpp,
// kMaxMethodName); refusing them here answers at once instead of waiting.
constexpr size_t kMaxMethodName = 32;

using Clock = std::chrono::steady_clock;

void usage(FILE *out)
{
    std::fprintf(out,
"Usage: memtirl learn --method M [--wait] [--seed S] [--max-clusters K]\n"
"                     [--max-iterations N] [--cancel-running] [--timeout SEC]\n"
"                     [--summary-start MODE] [--incremental on|off]\n"
"                     [--incremental-every N] [--incremental-seconds S] [--lcm-url URL]\n"
"       memtirl status [--window SEC] [--lcm-url URL]\n"
"       memtirl learn-files --mdp FILE --demos FILE --method M --out FILE [...]\n"
"                           (learns in this process from files; see learn-files --help)\n"
"       memtirl --help\n"
"\n"
"learn    sends a LEARN_REQUEST to memtirl-learner. With --wait it follows the\n"
"         run on LEARNER_STATUS (a progress bar when stdout is a terminal,\n"
"         plain lines otherwise) and prints the LEARNED_MODEL that answers it:\n"
"         per behaviour the weights, the size, and the action the policy takes\n"
"         in every state reachable from the start distribution.\n"
"  --method M          memtirl, emmlirl, dpmbirl or maxent (the daemon decides\n"
"                      what it knows; at most 32 characters of [A-Za-z0-9_-])\n"
"  --wait              wait for the model and print it\n"
"  --seed S            seed of the run, an int64 (default 1)\n"
"  --max-clusters K    ME-MTIRL start clusters / EM-MLIRL K, 0..%d (default 0:\n"
"                      method default)\n"
"  --max-iterations N  0..1000000 (default 0: method default)\n"
"  --cancel-running    cancel a run in progress instead of queueing behind it\n"
"  --timeout SEC       give up waiting after SEC seconds, (0, 1000000] (default 600)\n"
"  --summary-start M   start distribution of the policy summary: single,\n"
"                      conveyor-empty-list, conveyor, uniform (default %s)\n"
"  --incremental on|off  on: learn now (warm from the last model when the\n"
"                      method is memtirl) and keep learning with these options\n"
"                      after every N new demonstrations or S seconds; off: learn\n"
"                      now and stop those updates (default: neither)\n"
"  --incremental-every N   new demonstrations per update, 0..20000 (default 0:\n"
"                      the daemon's --incremental-every)\n"
"  --incremental-seconds S also update after S seconds with any new one,\n"
"                      0..86400 (default 0: the daemon's --incremental-seconds)\n"
"status   listens for --window SEC, (0, 1000000] (default 2.5), and prints the latest\n"
"         LEARNER_STATUS, SIM_STATUS and EXECUTOR_STATUS heard.\n"
"  --lcm-url URL       LCM URL (default $LCM_DEFAULT_URL; a udpm URL gets\n"
"                      recv_buf_size=4194304 added so large models arrive)\n"
"Both take the bus options (docs/security.md); only signed messages are heard:\n"
MEMTIRL_BUS_OPTIONS_HELP
"\n"
"Channels: publishes LEARN_REQUEST; subscribes LEARNER_STATUS, LEARNED_MODEL,\n"
"SIM_STATUS, EXECUTOR_STATUS.\n"
"Exit codes:\n"
"  0   success (status: something was heard)\n"
"  1   the run failed or was cancelled (status: nothing heard)\n"
"  64  bad command line (unknown option, malformed or out-of-range value;\n"
"      also a ttl above 0 without --multi-host)\n"
"  69  LCM could not be created or its UDP port bound\n"
"  74  sending LEARN_REQUEST or receiving failed\n"
"  75  no model within --timeout\n"
"  78  no bus key given, or the key file was refused (docs/security.md)\n"
MT_EXIT_SEE_README "\n",
                 int(memtirl::learned_model_t::MAX_BEHAVIOURS), om_start_mode_name(OM_START_DEFAULT));
}

std::string lcm_url(const std::string &given)
{
    std::string url = given;
    if (url.empty()) {
        const char *env = std::getenv("LCM_DEFAULT_URL");
        url = env ? env : "udpm://239.255.76.67:7667?ttl=0";
    }
    if (url.rfind("udpm://", 0) == 0 && url.find("recv_buf_size") == std::string::npos)
        url += std::string(url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=4194304";
    return url;
}

/** The bus options of every subcommand. */
struct BusOptions {
    std::string key_file;
    bool no_auth = false;
    bool multi_host = false;
    /** Handles --key-file, --no-auth, --multi-host; false if @p c is none of them. */
    bool take(int c, const char *arg)
    {
        if (c == kKeyOpt) key_file = arg;
        else if (c == kNoAuthOpt) no_auth = true;
        else if (c == kMultiOpt) multi_host = true;
        else return false;
        return true;
    }
    static constexpr int kKeyOpt = 1000, kNoAuthOpt = 1001, kMultiOpt = 1002;
    /** The signer/verifier, or null after printing why (the URL check included). */
    /** The auth object, or null after printing why; *code is then the exit code. */
    memtirl::BusAuthPtr open(const std::string &url, int *code) const
    {
        char err[512];
        *code = MT_EXIT_USAGE;
        if (memtirl_bus_url_check(url.c_str(), multi_host, err, sizeof err) != 0) {
            std::fprintf(stderr, "memtirl: %s\n", err);
            return nullptr;
        }
        *code = MT_EXIT_CONFIG;
        memtirl::BusAuthPtr a(memtirl_bus_auth_from_options(key_file.empty() ? nullptr : key_file.c_str(),
                                                            no_auth, err, sizeof err));
        if (!a) std::fprintf(stderr, "memtirl: %s\n", err);
        else memtirl_bus_auth_set_name(a.get(), "memtirl");
        return a;
    }
    /** Local-only filter once subscribed; false after printing why. */
    bool local_only(const std::string &url, memtirl_bus_local_t *loc) const
    {
        char err[512];
        if (multi_host) return true;
        if (memtirl_bus_local_only(url.c_str(), loc, err, sizeof err) == 0) return true;
        std::fprintf(stderr, "memtirl: %s\n", err);
        return false;
    }
};
#define MEMTIRL_CLI_BUS_OPTS                                                   \
    {"key-file", required_argument, nullptr, BusOptions::kKeyOpt},             \
        {"no-auth", no_argument, nullptr, BusOptions::kNoAuthOpt},             \
        {"multi-host", no_argument, nullptr, BusOptions::kMultiOpt}

void print_bus(const char *who, int64_t accepted, int64_t unsigned_msgs, int64_t bad_mac,
               int64_t replayed, int64_t unknown_version, int64_t local_dropped)
{
    std::printf("  bus%s: accepted %lld; refused unsigned %lld, bad_mac %lld, replayed %lld, "
                "unknown_version %lld; local-only dropped %lld\n",
                who, (long long)accepted, (long long)unsigned_msgs, (long long)bad_mac,
                (long long)replayed, (long long)unknown_version, (long long)local_dropped);
}

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int64_t wall_utime() { return mt_wall_us(); }

/** Waits up to @p ms for LCM traffic and handles what is ready. False on error. */
bool pump(lcm::LCM &lcm, int ms)
{
    struct pollfd p = {lcm.getFileno(), POLLIN, 0};
    int n = poll(&p, 1, ms);
    if (n < 0) return errno == EINTR;
    if (n > 0 && (p.revents & POLLIN)) {
        if (lcm.handle() != 0) return false;
        while (lcm.handleTimeout(0) > 0) {
        }
    }
    return true;
}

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
    void report() const
    {
        if (total == 0) return;
        std::string by;
        for (int i = 0; i < MEMTIRL_WIRE_NUM_COUNTERS; ++i)
            if (rejected[i])
                by += std::string(by.empty() ? "" : ", ") +
                      memtirl_wire_reason_name(static_cast<memtirl_wire_reason_t>(i + 1)) + " " +
                      std::to_string(rejected[i]);
        std::fprintf(stderr, "memtirl: refused %lld malformed message(s) (%s); last: %s\n", (long long)total,
                     by.c_str(), last.c_str());
    }
};

/** " wire rejected: short 0 fingerprint 0 ..." for a status type's wire_rejected[]. */
std::string wire_counters(const int64_t *c)
{
    std::string s = "  wire rejected:";
    for (int i = 0; i < MEMTIRL_WIRE_NUM_COUNTERS; ++i)
        s += std::string(" ") + memtirl_wire_reason_name(static_cast<memtirl_wire_reason_t>(i + 1)) + " " +
             std::to_string(c[i]);
    return s + "\n";
}

const char *status_state_name(int s)
{
    switch (s) {
    case memtirl::learner_status_t::STATE_IDLE: return "idle";
    case memtirl::learner_status_t::STATE_LEARNING: return "learning";
    case memtirl::learner_status_t::STATE_ERROR: return "error";
    }
    return "?";
}

const char *update_name(int u)
{
    switch (u) {
    case memtirl::learned_model_t::UPDATE_REQUEST: return "on request";
    case memtirl::learned_model_t::UPDATE_WARM: return "incremental, warm-started";
    case memtirl::learned_model_t::UPDATE_COLD: return "incremental, from scratch";
    }
    return "?";
}

/** The change of a model against its parent (learned_model_t and learner_status_t share the fields). */
void print_lineage(const char *indent, int update, int64_t parent, int added, int moved, double dw, int states,
                   int b_added, int b_removed)
{
    if (parent == 0) {
        std::printf("%slearned %s, no parent model\n", indent, update_name(update));
        return;
    }
    std::printf("%slearned %s; against parent model %lld: %d demonstrations added, %d moved behaviour, "
                "largest weight change %.4g, %d policy states changed, behaviours %+d/-%d\n",
                indent, update_name(update), (long long)parent, added, moved, dw, states, b_added, b_removed);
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
    for (int d = 0; d < m.num_behaviours; ++d) {
        const auto &b = m.behaviours[size_t(d)];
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
            continue;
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

int cmd_learn(int argc, char **argv)
{
    std::string method, url;
    bool wait = false, cancel = false;
    int64_t seed = 1;
    int clusters = 0, iterations = 0;
    double timeout = 600;
    int summary_start = OM_START_DEFAULT;
    BusOptions bus;
    int incremental = memtirl::learn_request_t::INCREMENTAL_KEEP, every = 0, every_s = 0;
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
        case kMethod: method = v; break;
        case kWait: wait = true; break;
        case kSeed: ok = !mt_opt_int64(kProg, n, v, INT64_MIN, INT64_MAX, &seed); break;
        case kClusters: ok = !mt_opt_int(kProg, n, v, 0, memtirl::learned_model_t::MAX_BEHAVIOURS, &clusters); break;
        case kIter: ok = !mt_opt_int(kProg, n, v, 0, 1000000, &iterations); break;
        case kCancel: cancel = true; break;
        case kTimeoutOpt: ok = !mt_opt_double(kProg, n, v, 0, 1e6, MT_PARSE_LO_OPEN, &timeout); break;
        case kUrl: url = v; break;
        case kSummary:
            summary_start = om_start_mode_from_name(v);
            ok = summary_start >= 0;
            if (!ok)
                std::fprintf(stderr, "memtirl: %s: '%s' is not single, conveyor-empty-list, conveyor or uniform\n", n, v);
            break;
        case kIncr: ok = parse_incremental(n, v, &incremental); break;
        case kEvery: ok = !mt_opt_int(kProg, n, v, 0, 20000, &every); break;
        case kEverySeconds: ok = !mt_opt_int(kProg, n, v, 0, 86400, &every_s); break;
        case 'h': usage(stdout); return kOk;
        default:
            if (bus.take(c, optarg)) break;
            usage(stderr);
            return kUsage;
        }
        if (!ok) return kUsage; // the message is printed
    }
    if (optind < argc) {
        std::fprintf(stderr, "memtirl learn: unexpected argument '%s'\n", argv[optind]);
        return kUsage;
    }
    if (method.empty()) {
        std::fprintf(stderr, "memtirl learn: --method is required\n");
        return kUsage;
    }
    const bool method_ok = method.size() <= kMaxMethodName &&
                           std::all_of(method.begin(), method.end(), [](char ch) {
                               return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
                           });
    if (!method_ok) {
        std::fprintf(stderr, "memtirl learn: --method '%s': at most %zu characters of [A-Za-z0-9_-] "
                     "(the learner would refuse it)\n", method.c_str(), kMaxMethodName);
        return kUsage;
    }
    const std::string full_url = lcm_url(url);
    int bus_code = 0;
    memtirl::BusAuthPtr auth = bus.open(full_url, &bus_code);
    if (!auth) return bus_code;
    lcm::LCM lcm(full_url);
    // getFileno() binds udpm's receive socket; without it a port that cannot
    // be bound leaves subscriptions without a C handle.
    if (!lcm.good() || lcm.getFileno() < 0) {
        std::fprintf(stderr, "memtirl: cannot create LCM on %s (bad URL, or its UDP port cannot be bound)\n",
                     lcm_url(url).c_str());
        return kLcm;
    }
    LearnWatcher w;
    // Unique enough across clients: microseconds since the epoch, never 0.
    w.request_id = wall_utime() ^ (int64_t(getpid()) << 48);
    if (w.request_id <= 0) w.request_id = -w.request_id + 1;
    memtirl::BusSubscription<LearnWatcher> s1(auth.get(), lcm, "LEARNER_STATUS", &LearnWatcher::status_cb, &w);
    memtirl::BusSubscription<LearnWatcher> s2(auth.get(), lcm, "LEARNED_MODEL", &LearnWatcher::model_cb, &w);
    memtirl_bus_local_t local;
    if (!bus.local_only(full_url, &local)) return kLcm;

    memtirl::learn_request_t req;
    req.utime = wall_utime();
    req.seq = 0;
    req.request_id = w.request_id;
    req.method = method;
    req.if_busy = cancel ? memtirl::learn_request_t::IF_BUSY_CANCEL_RUNNING
                         : memtirl::learn_request_t::IF_BUSY_QUEUE;
    req.seed = seed;
    req.max_clusters = int32_t(clusters);
    req.max_iterations = int32_t(iterations);
    req.incremental = int8_t(incremental);
    req.incremental_every = every;
    req.incremental_seconds = every_s;
    if (memtirl::bus_publish(auth.get(), lcm, "LEARN_REQUEST", req) != 0) {
        std::fprintf(stderr, "memtirl: publishing LEARN_REQUEST failed\n");
        return kIo;
    }
    std::fprintf(stderr, "memtirl: request %lld (%s) sent\n", (long long)w.request_id, method.c_str());
    if (!wait) return kOk;

    const bool tty = isatty(STDOUT_FILENO);
    const auto t0 = Clock::now();
    auto last_line = t0 - std::chrono::seconds(10);
    int last_iteration = -1;
    bool bar_shown = false;
    while (!w.model) {
        if (since(t0) > timeout) {
            if (bar_shown) std::printf("\n");
            std::fprintf(stderr, "memtirl: no model for request %lld after %.0f s\n",
                         (long long)w.request_id, timeout);
            w.gate.report();
            return kTimedOut;
        }
        if (!pump(lcm, 200)) {
            std::fprintf(stderr, "memtirl: LCM receive failed\n");
            return kIo;
        }
        if (!w.status_new || !w.status) continue;
        w.status_new = false;
        const auto &s = *w.status;
        if (s.request_id != w.request_id) {
            if (!tty && since(last_line) >= 5.0) {
                std::printf("waiting: learner %s on request %lld, %d queued\n",
                            status_state_name(s.state), (long long)s.request_id, s.queued_requests);
                std::fflush(stdout);
                last_line = Clock::now();
            }
            continue;
        }
        if (s.state != memtirl::learner_status_t::STATE_LEARNING) continue;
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
    if (bar_shown) std::printf("\n");
    w.gate.report();
    print_model(*w.model, summary_start);
    return w.model->status == memtirl::learned_model_t::STATUS_OK ? kOk : kFailed;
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
    if (!lcm.good() || lcm.getFileno() < 0) {
        std::fprintf(stderr, "memtirl: cannot create LCM on %s (bad URL, or its UDP port cannot be bound)\n",
                     lcm_url(url).c_str());
        return kLcm;
    }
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
    if (w.learner) {
        const auto &s = *w.learner;
        std::printf("LEARNER_STATUS (%.1f s ago): %s, up %.0f s, request %lld %s it %d obj %.6g "
                    "|g| %.3e clusters %d progress %.0f%%, %d queued\n"
                    "  demonstrations held %d, accepted %lld, duplicates %lld; models published %lld, last %lld\n"
                    "  rejected: decode %lld range %lld inadmissible %lld length %lld nonfinite %lld "
                    "size %lld request %lld\n",
                    age(s.utime), status_state_name(s.state), s.uptime, (long long)s.request_id,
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
    } else {
        std::printf("LEARNER_STATUS: not heard in %.1f s\n", window);
    }
    if (w.sim) {
        const auto &s = *w.sim;
        std::printf("SIM_STATUS (%.1f s ago): run %lld seed %lld, up %.0f s, sim time %.1f s, "
                    "real-time factor %.2f, speed %.2f%s, batch %d\n"
                    "  commands %lld (rejected %lld), actions ok %lld failed %lld, batches %lld, "
                    "octomap updates %lld\n",
                    age(s.utime), (long long)s.run_id, (long long)s.seed, s.uptime, s.sim_time,
                    s.real_time_factor, s.speed, s.paused ? " (paused)" : "", s.batch_id,
                    (long long)s.commands_received, (long long)s.commands_rejected,
                    (long long)s.actions_succeeded, (long long)s.actions_failed,
                    (long long)s.batches_completed, (long long)s.octomap_updates);
        std::fputs(wire_counters(s.wire_rejected).c_str(), stdout);
        print_bus("", s.auth_accepted, s.auth_unsigned, s.auth_bad_mac, s.auth_replayed, s.auth_unknown_version, s.local_only_dropped);
        if (!s.last_error.empty()) std::printf("  last error: %s\n", s.last_error.c_str());
    } else {
        std::printf("SIM_STATUS: not heard in %.1f s\n", window);
    }
    if (w.executor) {
        const auto &s = *w.executor;
        static const char *modes[] = {"expert", "evaluate"};
        static const char *states[] = {"waiting", "running", "done", "error"};
        std::printf("EXECUTOR_STATUS (%.1f s ago): %s, %s, up %.0f s, model %lld behaviour %d, "
                    "episode %d/%d, steps %lld\n"
                    "  commands %lld, timed out %lld, failed %lld, retries %lld, inadmissible %lld, "
                    "vanished %lld, sim restarts %lld, demonstrations %lld, models rejected %lld\n",
                    age(s.utime), (s.mode >= 0 && s.mode < 2) ? modes[s.mode] : "?",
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
    } else {
        std::printf("EXECUTOR_STATUS: not heard in %.1f s\n", window);
    }
    w.gate.report();
    return (w.learner || w.sim || w.executor) ? kOk : kFailed;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return kUsage;
    }
    const std::string cmd = argv[1];
    if (cmd == "-h" || cmd == "--help") {
        usage(stdout);
        return kOk;
    }
    if (cmd == "learn") return cmd_learn(argc - 1, argv + 1);
    if (cmd == "learn-files") return learn_files_main(argc - 1, argv + 1);
    if (cmd == "status") return cmd_status(argc - 1, argv + 1);
    std::fprintf(stderr, "memtirl: unknown command '%s'\n", cmd.c_str());
    usage(stderr);
    return kUsage;
}
