// What the `memtirl` subcommands share: usage, the LCM URL, bus options,
// the receive gate's report and the status helpers (cli.hpp).
#include "cli.hpp"

#include <cerrno>
#include <cstdlib>

#include <poll.h>

#include "memtirl/learned_model_t.hpp"
#include "memtirl/onion_mdp.h"

namespace memtirl_cli {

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

bool BusOptions::take(int c, const char *arg)
{
    if (c == kKeyOpt) key_file = arg;
    else if (c == kNoAuthOpt) no_auth = true;
    else if (c == kMultiOpt) multi_host = true;
    else return false;
    return true;
}

memtirl::BusAuthPtr BusOptions::open(const std::string &url, int *code) const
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

bool BusOptions::local_only(const std::string &url, memtirl_bus_local_t *loc) const
{
    char err[512];
    if (multi_host) return true;
    if (memtirl_bus_local_only(url.c_str(), loc, err, sizeof err) == 0) return true;
    std::fprintf(stderr, "memtirl: %s\n", err);
    return false;
}

bool lcm_ready(lcm::LCM &lcm, const std::string &full_url)
{
    // getFileno() binds udpm's receive socket; without it a port that cannot
    // be bound leaves subscriptions without a C handle.
    if (lcm.good() && lcm.getFileno() >= 0) return true;
    std::fprintf(stderr, "memtirl: cannot create LCM on %s (bad URL, or its UDP port cannot be bound)\n",
                 full_url.c_str());
    return false;
}

void print_bus(const char *who, int64_t accepted, int64_t unsigned_msgs, int64_t bad_mac,
               int64_t replayed, int64_t unknown_version, int64_t local_dropped)
{
    std::printf("  bus%s: accepted %lld; refused unsigned %lld, bad_mac %lld, replayed %lld, "
                "unknown_version %lld; local-only dropped %lld\n",
                who, (long long)accepted, (long long)unsigned_msgs, (long long)bad_mac,
                (long long)replayed, (long long)unknown_version, (long long)local_dropped);
}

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

void Gate::report() const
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

const char *status_state_name(int s)
{
    switch (s) {
    case memtirl::learner_status_t::STATE_IDLE: return "idle";
    case memtirl::learner_status_t::STATE_LEARNING: return "learning";
    case memtirl::learner_status_t::STATE_ERROR: return "error";
    }
    return "?";
}

static const char *update_name(int u)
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

} // namespace memtirl_cli
