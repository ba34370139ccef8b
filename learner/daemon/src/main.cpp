// memtirl-learner: reads options, then hands over to run_daemon() (daemon.cpp),
// which owns the LCM loop and the learning thread.
#include <cstdio>
#include <cstdlib>
#include <string>

#include <getopt.h>

#include "memtirl/bus_lcm.h"
#include "memtirl/daemon/daemon.hpp"
#include "memtirl/demonstration_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/proc.h"

using memtirl::daemon::DaemonConfig;

namespace {

void usage(FILE *out)
{
    std::fprintf(out,
"Usage: memtirl-learner [OPTIONS]\n"
"\n"
"The learning daemon: stores demonstrations durably, learns on request\n"
"(ME-MTIRL and the baselines of the learner library) on a worker thread,\n"
"publishes progress and learned models. See docs/learner-daemon.md.\n"
"\n"
"Options:\n"
"  --lcm-url URL       LCM provider URL (default: $LCM_DEFAULT_URL, else\n"
"                      udpm://239.255.76.67:7667?ttl=0)\n"
"  --recv-buf BYTES    receive buffer added to a udpm URL without recv_buf_size,\n"
"                      0..2^30 (default 4194304; 0 leaves the URL as given)\n"
"  --store DIR         durable store directory (created if absent): DIR/store.log\n"
"                      (the log), DIR/model-id (model ids are never reused);\n"
"                      damage inside the log is saved to\n"
"                      DIR/store.log.damaged-* and status shows DEGRADED until\n"
"                      those files are removed. Without it nothing survives a\n"
"                      restart.\n"
"  --status-hz HZ      LEARNER_STATUS rate, [0.01, 1000] (default 1)\n"
"  --progress-hz HZ    extra LEARNER_STATUS on learning progress, at most this\n"
"                      often, [0, 1000] (default 5; 0 = none)\n"
"  --experts FILE      true expert weights (domain behaviours format), used only\n"
"                      to compute the ILE of a model\n"
"  --evaluate-labels   subscribe DEMONSTRATION_LABEL and use the labels only for\n"
"                      the ILE (needs --experts); never given to the learner\n"
"  --mdp FILE          learn on this problem (memtirl-mdp JSON, docs/mdp.md;\n"
"                      e.g. from memtirl-problem) instead of the onion MDP: its\n"
"                      discount, horizon and start are used, demonstrations are\n"
"                      checked against it (states, admissible actions, possible\n"
"                      transitions) and --experts needs one weight per feature;\n"
"                      at most 4096 states, 127 actions, 64 features (the\n"
"                      message bounds). Give each problem its own --store\n"
"  --start MODE        onion MDP only: start distribution of the learner's MDP\n"
"                      (the states the ILE covers): single, conveyor-empty-list,\n"
"                      conveyor, uniform (default %s)\n"
"  --steps T           horizon of the learner's MDP, 1..%d (default 50; with\n"
"                      --mdp it replaces the file's horizon)\n"
"  --failure-probs F   onion MDP only: per-action failure probabilities, one\n"
"                      'ActionName p [tries]' per line (memtirl-sim-calibrate\n"
"                      --failures-out); default: the paper's 0.05 for every action\n"
"  --max-demos N       demonstrations held at most, 1..%d (default the maximum)\n"
"  --max-store-bytes B demonstrations are refused once DIR/store.log would grow\n"
"                      beyond B bytes (default 268435456; 0 = no limit; models\n"
"                      are always stored)\n"
"  --max-demos-per-sender N\n"
"                      demonstrations held from one sender_id at most (default\n"
"                      --max-demos / 2; 0 = no share), so that one sender cannot\n"
"                      fill the store for the others\n"
"  --sender-rate R     demonstrations per second per sender_id, a token bucket\n"
"                      (default 2000; 0 = no limit)\n"
"  --sender-burst N    bucket size of --sender-rate (default 4000)\n"
"  --max-senders N     token buckets at most; more senders share one (default 1024)\n"
"  --max-queue N       queued learn requests at most, 1..1024 (default 8)\n"
"  --lcm-queue N       DEMONSTRATION messages LCM may hold for the loop before it\n"
"                      drops new ones, 30..1000000 (default 10000)\n"
"  --republish SEC     re-publish the last model every SEC seconds, [0, 86400]\n"
"                      (default 0: only at start and after each run)\n"
"  --incremental       incremental mode from the start (off by default; a\n"
"                      LEARN_REQUEST with incremental ON turns it on too): after\n"
"                      every --incremental-every new demonstrations, or\n"
"                      --incremental-seconds with any new one, learn again over\n"
"                      all of them, warm-started from the last model (memtirl),\n"
"                      and publish the model with its parent and what changed\n"
"  --incremental-every N   new demonstrations per update, 1..20000 (default 16)\n"
"  --incremental-seconds S also update S seconds after the last update when any\n"
"                      demonstration is new, 0..86400 (default 0: never by time)\n"
"  --incremental-method M  method of the updates of --incremental (default\n"
"                      memtirl, the one with a warm start; others learn from\n"
"                      scratch each time)\n"
"  --verbose           log every request\n"
MEMTIRL_BUS_OPTIONS_HELP
"  -h, --help          this text\n"
"\n"
"Channels:\n"
"  subscribes DEMONSTRATION (memtirl.demonstration_t), LEARN_REQUEST\n"
"             (memtirl.learn_request_t), DEMONSTRATION_LABEL\n"
"             (memtirl.demonstration_label_t, only with --evaluate-labels)\n"
"  publishes  LEARNER_STATUS (memtirl.learner_status_t), LEARNED_MODEL\n"
"             (memtirl.learned_model_t; published only once stored: a model\n"
"             that cannot be stored is answered with STATUS_FAILED, model_id 0)\n"
"\n"
"Exit codes:\n"
"  0   stopped by SIGINT or SIGTERM (pending writes finished)\n"
"  64  bad command line (unknown option, malformed or out-of-range value;\n"
"      also a ttl above 0 without --multi-host)\n"
"  65  the store file is not a store and cannot be repaired; the --mdp file is\n"
"      malformed (the message names the position)\n"
"  66  the --experts, --failure-probs or --mdp file cannot be read\n"
"  69  LCM could not be created or its UDP port bound\n"
"  70  the learner's MDP could not be built\n"
"  71  a pipe or the signal handlers could not be set up\n"
"  74  the store cannot be created, read or written\n"
"  78  the --experts or --failure-probs file is invalid (also: wrong weight count\n"
"      for --mdp); the --mdp problem exceeds the message bounds; no bus key given,\n"
"      or the key file was refused (not 0600, not ours, malformed; docs/security.md)\n"
MT_EXIT_SEE_README "\n",
                 om_start_mode_name(OM_START_DEFAULT), int(memtirl::demonstration_t::MAX_STEPS),
                 int(memtirl::learned_model_t::MAX_DEMOS));
}

constexpr const char *kProgName = "memtirl-learner";

} // namespace

int main(int argc, char **argv)
{
    DaemonConfig cfg;
    enum { kUrl = 256, kRecv, kStore, kHz, kProg, kExperts, kLabels, kStart, kSteps, kMaxDemos,
           kMaxQueue, kRepub, kVerbose, kLcmQueue, kMaxStoreBytes, kPerSender, kSenderRate,
           kSenderBurst, kMaxSenders, kKey, kNoAuth, kMulti, kFailures, kIncr, kIncrEvery, kIncrSeconds,
           kIncrMethod, kMdp };
    static const struct option opts[] = {
        {"lcm-url", required_argument, nullptr, kUrl},
        {"recv-buf", required_argument, nullptr, kRecv},
        {"store", required_argument, nullptr, kStore},
        {"status-hz", required_argument, nullptr, kHz},
        {"progress-hz", required_argument, nullptr, kProg},
        {"experts", required_argument, nullptr, kExperts},
        {"evaluate-labels", no_argument, nullptr, kLabels},
        {"mdp", required_argument, nullptr, kMdp},
        {"start", required_argument, nullptr, kStart},
        {"steps", required_argument, nullptr, kSteps},
        {"failure-probs", required_argument, nullptr, kFailures},
        {"max-demos", required_argument, nullptr, kMaxDemos},
        {"max-queue", required_argument, nullptr, kMaxQueue},
        {"republish", required_argument, nullptr, kRepub},
        {"lcm-queue", required_argument, nullptr, kLcmQueue},
        {"max-store-bytes", required_argument, nullptr, kMaxStoreBytes},
        {"max-demos-per-sender", required_argument, nullptr, kPerSender},
        {"sender-rate", required_argument, nullptr, kSenderRate},
        {"sender-burst", required_argument, nullptr, kSenderBurst},
        {"max-senders", required_argument, nullptr, kMaxSenders},
        {"verbose", no_argument, nullptr, kVerbose},
        {"key-file", required_argument, nullptr, kKey},
        {"no-auth", no_argument, nullptr, kNoAuth},
        {"multi-host", no_argument, nullptr, kMulti},
        {"incremental", no_argument, nullptr, kIncr},
        {"incremental-every", required_argument, nullptr, kIncrEvery},
        {"incremental-seconds", required_argument, nullptr, kIncrSeconds},
        {"incremental-method", required_argument, nullptr, kIncrMethod},
        {"help", no_argument, nullptr, 'h'},
        {nullptr, 0, nullptr, 0}};
    int c, li = -1;
    int64_t l = 0;
    int i = 0;
    while ((c = getopt_long(argc, argv, "h", opts, &li)) != -1) {
        // The option as written, for the error message.
        const std::string name = std::string("--") + (li >= 0 ? opts[li].name : "?");
        const char *n = name.c_str(), *v = optarg;
        li = -1;
        bool ok = true;
        switch (c) {
        case kUrl: cfg.lcm_url = v; break;
        case kRecv: ok = !mt_opt_int64(kProgName, n, v, 0, int64_t(1) << 30, &l); cfg.recv_buf_size = size_t(l); break;
        case kStore: cfg.store_dir = v; ok = !cfg.store_dir.empty(); break;
        case kHz: ok = !mt_opt_double(kProgName, n, v, 0.01, 1000, 0, &cfg.status_hz); break;
        case kProg: ok = !mt_opt_double(kProgName, n, v, 0, 1000, 0, &cfg.progress_hz); break;
        case kExperts: cfg.experts_path = v; break;
        case kFailures: cfg.failures_path = v; ok = !cfg.failures_path.empty(); break;
        case kLabels: cfg.evaluate_labels = true; break;
        case kStart: cfg.start_mode = om_start_mode_from_name(v); ok = cfg.start_mode >= 0; break;
        case kMdp: cfg.mdp_path = v; ok = !cfg.mdp_path.empty(); break;
        case kSteps: ok = !mt_opt_int(kProgName, n, v, 1, memtirl::demonstration_t::MAX_STEPS, &cfg.steps); cfg.steps_given = true; break;
        case kMaxDemos: ok = !mt_opt_int(kProgName, n, v, 1, memtirl::learned_model_t::MAX_DEMOS, &i); cfg.max_demos = size_t(i); break;
        case kMaxQueue: ok = !mt_opt_int(kProgName, n, v, 1, 1024, &i); cfg.max_queue = size_t(i); break;
        case kRepub: ok = !mt_opt_double(kProgName, n, v, 0, 86400, 0, &cfg.republish_s); break;
        case kVerbose: cfg.verbose = true; break;
        case kKey: cfg.key_file = v; ok = !cfg.key_file.empty(); break;
        case kNoAuth: cfg.no_auth = true; break;
        case kMulti: cfg.multi_host = true; break;
        case kLcmQueue: ok = !mt_opt_int(kProgName, n, v, 30, 1000000, &i); cfg.lcm_queue = size_t(i); break;
        case kMaxStoreBytes: ok = !mt_opt_int64(kProgName, n, v, 0, int64_t(1) << 50, &l); cfg.max_store_bytes = uint64_t(l); break;
        case kPerSender: ok = !mt_opt_int(kProgName, n, v, 0, memtirl::learned_model_t::MAX_DEMOS, &i); cfg.max_demos_per_sender = i; break;
        case kSenderRate: ok = !mt_opt_double(kProgName, n, v, 0, 1e7, 0, &cfg.sender_rate); break;
        case kSenderBurst: ok = !mt_opt_double(kProgName, n, v, 1, 1e7, 0, &cfg.sender_burst); break;
        case kMaxSenders: ok = !mt_opt_int(kProgName, n, v, 1, 1000000, &i); cfg.max_senders = size_t(i); break;
        case kIncr: cfg.incremental = true; break;
        case kIncrEvery: ok = !mt_opt_int(kProgName, n, v, 1, 20000, &cfg.incremental_every); break;
        case kIncrSeconds: ok = !mt_opt_int(kProgName, n, v, 0, 86400, &cfg.incremental_seconds); break;
        case kIncrMethod:
            cfg.incremental_method = v;
            ok = memtirl::learner::make_method(cfg.incremental_method) != nullptr;
            if (!ok) std::fprintf(stderr, "memtirl-learner: %s: no method '%s'\n", n, v);
            break;
        case 'h': usage(stdout); return memtirl::daemon::kExitOk;
        default: usage(stderr); return memtirl::daemon::kExitUsage;
        }
        if (!ok) {
            // The numeric parsers said why; the rest are the names and paths.
            if (c == kStart)
                std::fprintf(stderr, "memtirl-learner: %s: '%s' is not single, conveyor-empty-list, conveyor or uniform\n", n, v);
            else if (c == kStore)
                std::fprintf(stderr, "memtirl-learner: %s: the directory name is empty\n", n);
            else if (c == kMdp)
                std::fprintf(stderr, "memtirl-learner: %s: the file name is empty\n", n);
            return memtirl::daemon::kExitUsage;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "memtirl-learner: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return memtirl::daemon::kExitUsage;
    }
    if (!cfg.mdp_path.empty() && cfg.start_mode >= 0) {
        std::fprintf(stderr, "memtirl-learner: --start is for the onion MDP; an --mdp file has its own start\n");
        return memtirl::daemon::kExitUsage;
    }
    if (!cfg.mdp_path.empty() && !cfg.failures_path.empty()) {
        std::fprintf(stderr, "memtirl-learner: --failure-probs is for the onion MDP; an --mdp file has its own transitions\n");
        return memtirl::daemon::kExitUsage;
    }
    if (cfg.evaluate_labels && cfg.experts_path.empty()) {
        std::fprintf(stderr, "memtirl-learner: --evaluate-labels needs --experts\n");
        return memtirl::daemon::kExitUsage;
    }
    return memtirl::daemon::run_daemon(cfg);
}
