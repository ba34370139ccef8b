#include "memtirl/daemon/daemon.hpp"

#include <algorithm>
#include <cstdint>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "memtirl/daemon/incremental.hpp"
#include "memtirl/daemon/limiter.hpp"
#include "memtirl/proc/input.h"
#include "memtirl/bus_lcm.hpp"
#include "memtirl/daemon/store.hpp"
#include "memtirl/daemon/validate.hpp"
#include "memtirl/demonstration_label_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learned_behaviour_t.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/proc.h"

namespace memtirl::daemon {

namespace ml = memtirl::learner;
using Clock = std::chrono::steady_clock;

namespace {

// utime of outgoing messages (the wall clock); intervals use Clock.
int64_t wall_utime() { return mt_wall_us(); }

std::string fmt_g(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

double seconds_between(Clock::time_point a, Clock::time_point b)
{
    return std::chrono::duration<double>(b - a).count();
}

bool make_pipe(int fds[2])
{
    if (pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0) return false;
    return true;
}

void drain_fd(int fd)
{
    char buf[256];
    while (read(fd, buf, sizeof buf) > 0) {
    }
}

/** What the worker is given: everything it reads is its own copy, except the
 *  MDP and experts, which are immutable once the daemon runs. */
struct Job {
    Request request;
    std::vector<ml::Trajectory> demos;
    std::vector<int64_t> demo_ids;
    std::vector<int> labels; ///< true behaviour per demo (evaluation), -1 unknown
    std::optional<memtirl::learned_model_t> parent; ///< the last successful model: lineage, warm start
    int8_t update = memtirl::learned_model_t::UPDATE_REQUEST;
    bool removal_moves = true; ///< MemtirlWarmStart::removal_moves of a warm update
};

struct JobResult {
    Request request;
    memtirl::learned_model_t model{}; ///< model_id, seq, utime filled by the loop
    Clock::time_point learning_ended;
    Clock::time_point converted; ///< model built from the result
    Clock::time_point evaluated; ///< ILE done (== converted without one)
    bool nonfinite = false;
};

constexpr int kRejectKinds = 8;

/** Why an otherwise valid demonstration was not accepted (status counters refused_*). */
enum Refusal { kRefusedDisk = 0, kRefusedFull, kRefusedSenderFull, kRefusedRate, kRefusalKinds };
const char *const kRefusalNames[kRefusalKinds] = {"disk", "full", "sender-share", "rate"};
/** Warm updates between two that run the removal moves unconditionally. */
constexpr int64_t kRemovalEvery = 4;
/** How long a shutdown waits for the learning thread before leaving it behind. */
constexpr int kWorkerStopMs = 700;

} // namespace

std::string with_recv_buf(const std::string &url, size_t bytes)
{
    if (bytes == 0 || url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size") != std::string::npos)
        return url;
    return url + (url.find('?') == std::string::npos ? "?" : "&") +
           "recv_buf_size=" + std::to_string(bytes);
}

namespace {

/** The daemon's single state struct. */
class Daemon {
public:
    explicit Daemon(const DaemonConfig &cfg)
        : cfg_(cfg), limiter_(cfg.sender_rate, cfg.sender_burst, cfg.max_senders)
    {
        mt_log_init(&log_, "memtirl-learner", 1.0);
        log_.verbose = cfg.verbose;
    }
    ~Daemon() { shutdown_worker(); close_pipes(); }

    int run();

private:
    // --- setup ---
    int init();
    int build_mdp();
    /** The MDP demonstrations are checked against: null for the onion MDP
     *  (validate.cpp then uses the domain library's own check). */
    const ml::TabularMdp *demo_mdp() const { return cfg_.mdp_path.empty() ? nullptr : &mdp_; }
    void close_pipes();

    // --- LCM handlers (main thread) ---
    void on_demonstration(const lcm::ReceiveBuffer *rbuf, const std::string &channel);
    void on_request(const lcm::ReceiveBuffer *rbuf, const std::string &channel);
    void on_label(const lcm::ReceiveBuffer *rbuf, const std::string &channel);
    // LCM's member-function subscriptions call through a pointer to member,
    // which GCC's -fsanitize=vptr breaks (the handler gets a bogus object);
    // plain functions with a context pointer work under every build.
    static void demo_cb(const lcm::ReceiveBuffer *r, const std::string &c, Daemon *d) { d->on_demonstration(r, c); }
    static void request_cb(const lcm::ReceiveBuffer *r, const std::string &c, Daemon *d) { d->on_request(r, c); }
    static void label_cb(const lcm::ReceiveBuffer *r, const std::string &c, Daemon *d) { d->on_label(r, c); }

    // --- loop pieces ---
    void commit_batch();
    void reject(Reject why, const std::string &text);
    /**
     * The one receive gate: every datagram of every channel passes here
     * before anything reads it. Runs the channel's generated wire check and
     * counts a failure by reason (wire_rejected) and in the coarse counter.
     */
    bool accept(const char *channel, const lcm::ReceiveBuffer *rbuf, memtirl_wire_check_fn check);
    void note_error(const std::string &text);
    void publish_status(Clock::time_point now);
    void log_rejections(Clock::time_point now, bool force);
    /** Counts a demonstration refused by the store or the rate limit. */
    void refuse(Refusal why, int64_t n, const std::string &text);
    void log_refusals(Clock::time_point now, bool force);
    /** Answers a run whose model could not be stored: never published as a model. */
    void model_not_stored(const JobResult &r, const std::string &why);
    void maybe_dispatch();
    void handle_worker_events(Clock::time_point now);
    void finish(JobResult &&r);
    void reply_failed(const Request &req, const std::string &why);
    /** Stores (fdatasync) then publishes; false (and nothing published as a
     *  model) when the store failed. @p store_s gets the store time. */
    bool publish_model(memtirl::learned_model_t &model, double *store_s, std::string *why);

    // --- worker thread ---
    void worker_main();
    JobResult run_job(Job &job);
    void shutdown_worker();

    DaemonConfig cfg_;
    // Declared before lcm_ so that LCM, whose subscriptions point into
    // them, is destroyed first.
    memtirl::BusAuthPtr auth_;
    memtirl_bus_local_t local_{};
    std::vector<std::unique_ptr<memtirl::BusSubscription<Daemon>>> subs_;
    std::unique_ptr<lcm::LCM> lcm_;
    std::string url_;
    DemoStore store_;
    SenderLimiter limiter_;
    uint64_t cut_bytes_at_start_ = 0;
    // Refusals since the last log line, by Refusal value.
    int64_t recent_refusals_[kRefusalKinds] = {};
    std::string recent_refusal_text_;
    Clock::time_point last_refusal_log_{};
    ml::TabularMdp mdp_;
    std::vector<ml::Behaviour> experts_;
    std::unordered_map<int64_t, int> labels_;

    int wake_[2] = {-1, -1};
    mt_log_t log_; ///< errors: printed at most once a second, the last one kept for status

    Clock::time_point started_ = Clock::now();
    int64_t status_seq_ = 0;
    int64_t model_seq_ = 0;
    memtirl::learner_status_t st_{}; // counters and last progress live here

    // Rejections since the last log line, by Reject value.
    int64_t recent_rejects_[kRejectKinds] = {};
    std::string recent_reject_text_;
    Clock::time_point last_reject_log_{};
    int64_t batch_accepted_ = 0;

    std::deque<Request> queue_;
    /** Incremental mode (docs/learner-daemon.md, "Incremental mode"). */
    struct Incremental {
        bool on = false;
        Request req;                ///< method, seed and limits of the updates
        int32_t every = 16, seconds = 0;
        Clock::time_point last{};   ///< the last update was dispatched
        size_t held_at_last = 0;    ///< demonstrations held then
        int64_t updates = 0;        ///< incremental models published
        int64_t warm_dispatched = 0;
    } inc_;
    void incremental_from(const Request &req);
    void maybe_incremental(Clock::time_point now);
    int64_t demos_since_model() const;
    /** The lineage fields of LEARNER_STATUS from the last published model. */
    void show_lineage(const memtirl::learned_model_t &m);
    /** The last STATUS_OK model: the parent of the next one. */
    std::optional<memtirl::learned_model_t> last_ok_;
    bool running_ = false;
    Request running_req_;
    Clock::time_point last_progress_status_{};
    bool io_error_ = false;

    // Worker interface.
    std::thread worker_;
    std::mutex mu_;
    std::condition_variable cv_;
    std::optional<Job> job_;            // guarded by mu_
    std::optional<JobResult> result_;   // guarded by mu_
    ml::Progress progress_;             // guarded by mu_
    bool progress_new_ = false;         // guarded by mu_
    bool quit_ = false;                 // guarded by mu_
    bool worker_exited_ = false;        // guarded by mu_
    std::condition_variable exited_cv_;
    std::atomic<bool> cancel_{false};
};

// The onion MDP, or the problem file of --mdp (its discount and start; its
// horizon unless --steps is given). A file MDP must fit the messages the
// daemon exchanges: int8 actions and int16 states in demonstration_t, the
// state and feature bounds of learned_behaviour_t.
int Daemon::build_mdp()
{
    if (cfg_.mdp_path.empty()) {
        const int start = cfg_.start_mode < 0 ? OM_START_DEFAULT : cfg_.start_mode;
        om_params_t failures;
        om_params_default(&failures);
        if (!cfg_.failures_path.empty()) {
            if (mt_input_readable("memtirl-learner", "--failure-probs", cfg_.failures_path.c_str()) != MT_EXIT_OK)
                return kExitNoInput;
            char err[512];
            if (om_params_read(cfg_.failures_path.c_str(), &failures, err, sizeof err) != 0) {
                std::fprintf(stderr, "memtirl-learner: --failure-probs: %s\n", err);
                return kExitConfig;
            }
        }
        auto mdp = ml::onion_mdp(start, 0.99, cfg_.steps, &failures);
        if (!mdp) {
            std::fprintf(stderr, "memtirl-learner: cannot build the MDP: %s\n", mdp.error().c_str());
            return kExitSoftware;
        }
        mdp_ = std::move(*mdp);
        return kExitOk;
    }
    if (mt_input_readable("memtirl-learner", "--mdp", cfg_.mdp_path.c_str()) != MT_EXIT_OK)
        return kExitNoInput;
    auto mdp = ml::load_mdp(cfg_.mdp_path);
    if (!mdp) {
        std::fprintf(stderr, "memtirl-learner: --mdp %s: %s\n", cfg_.mdp_path.c_str(), mdp.error().c_str());
        return kExitData;
    }
    if (cfg_.steps_given) mdp->horizon = cfg_.steps;
    if (mdp->discount >= 1.0 && mdp->horizon < 1) {
        std::fprintf(stderr, "memtirl-learner: --mdp %s: discount 1 needs a horizon (give --steps)\n",
                     cfg_.mdp_path.c_str());
        return kExitData;
    }
    const long max_states = std::min<long>(memtirl::learned_behaviour_t::MAX_STATES, INT16_MAX + 1L);
    if (mdp->num_states > max_states || mdp->num_actions > INT8_MAX ||
        mdp->num_features > memtirl::learned_behaviour_t::MAX_FEATURES) {
        std::fprintf(stderr,
                     "memtirl-learner: --mdp %s: %d states, %d actions, %d features; the daemon's messages "
                     "hold at most %ld states, %d actions and %d features (use memtirl learn-files)\n",
                     cfg_.mdp_path.c_str(), mdp->num_states, mdp->num_actions, mdp->num_features, max_states,
                     int(INT8_MAX), int(memtirl::learned_behaviour_t::MAX_FEATURES));
        return kExitConfig;
    }
    mdp_ = std::move(*mdp);
    std::fprintf(stderr, "memtirl-learner: MDP from %s: %d states, %d actions, %d features, discount %g, "
                         "horizon %d\n",
                 cfg_.mdp_path.c_str(), mdp_.num_states, mdp_.num_actions, mdp_.num_features, mdp_.discount,
                 mdp_.horizon);
    return kExitOk;
}

int Daemon::init()
{
    if (int rc = build_mdp(); rc != kExitOk) return rc;
    if (!cfg_.experts_path.empty()) {
        if (mt_input_readable("memtirl-learner", "--experts", cfg_.experts_path.c_str()) != MT_EXIT_OK)
            return kExitNoInput;
        auto ex = ml::load_behaviours(cfg_.experts_path, mdp_.num_features);
        if (!ex) {
            std::fprintf(stderr, "memtirl-learner: --experts: %s\n", ex.error().c_str());
            return kExitConfig;
        }
        experts_ = std::move(*ex);
    }

    DemoStore::OpenReport rep;
    StoreLimits limits;
    limits.mdp = demo_mdp();
    limits.max_demos = cfg_.max_demos;
    limits.max_store_bytes = cfg_.max_store_bytes;
    limits.max_per_sender = cfg_.max_demos_per_sender < 0 ? cfg_.max_demos / 2
                                                           : size_t(cfg_.max_demos_per_sender);
    Status s = store_.open(cfg_.store_dir, limits, &rep);
    if (!s) {
        std::fprintf(stderr, "memtirl-learner: store: %s\n", s.message().c_str());
        return s.code() == ml::ErrorCode::kIo ? kExitStoreIo : kExitStore;
    }
    if (rep.log.mirror_repaired > 0)
        std::fprintf(stderr, "memtirl-learner: store: %zu damaged record(s) of %s restored from its mirror "
                     "(the first at offset %llu); nothing lost\n", rep.log.mirror_repaired,
                     store_.log().path().c_str(), (unsigned long long)rep.log.mirror_first_repair);
    if (rep.log.mirror_fixed > 0)
        std::fprintf(stderr, "memtirl-learner: store: %zu record(s) of the mirror rewritten from the log\n",
                     rep.log.mirror_fixed);
    if (!rep.log.mirror_problem.empty())
        std::fprintf(stderr, "memtirl-learner: store: no mirror (%s): every record has one copy only\n",
                     rep.log.mirror_problem.c_str());
    if (rep.log.truncated) {
        char buf[512];
        char lost[96] = "";
        if (rep.log.tail_lost_records > 0)
            std::snprintf(lost, sizeof lost, " (%zu records: damage, not a torn append)",
                          rep.log.tail_lost_records);
        std::snprintf(buf, sizeof buf, "store%s: %s; cut %llu bytes%s at offset %llu%s%s",
                      rep.log.tail_lost_records > 0 ? " DEGRADED" : "", rep.log.problem.c_str(),
                      (unsigned long long)rep.log.cut_bytes, lost, (unsigned long long)rep.log.valid_bytes,
                      rep.log.saved_tail.empty() ? "" : ", saved to ", rep.log.saved_tail.c_str());
        std::fprintf(stderr, "memtirl-learner: %s\n", buf);
        st_.last_error = buf;
        cut_bytes_at_start_ = rep.log.cut_bytes;
    }
    if (!rep.log.damaged.empty()) {
        char buf[640];
        std::snprintf(buf, sizeof buf,
                      "store DEGRADED: %zu damaged region(s) of %llu bytes inside the store, about %zu "
                      "record(s) lost (%s); %s%s",
                      rep.log.damaged.size(), (unsigned long long)[&] {
                          uint64_t b = 0;
                          for (const Span &sp : rep.log.damaged) b += sp.length;
                          return b;
                      }(), rep.log.lost_records, rep.log.damage_problem.c_str(),
                      rep.repaired ? "saved to " : "NOT repaired: ",
                      rep.repaired ? rep.damage_file.c_str() : rep.rewrite_error.c_str());
        std::fprintf(stderr, "memtirl-learner: %s\n", buf);
        st_.last_error = buf;
    } else if (store_.degraded()) {
        std::fprintf(stderr, "memtirl-learner: store DEGRADED: %llu record(s) lost earlier (see %s/store.log.damaged-*; "
                     "remove those files to clear the state)\n",
                     (unsigned long long)store_.lost_records(), cfg_.store_dir.c_str());
    }
    if (!rep.rewrite_error.empty() && rep.log.damaged.empty())
        std::fprintf(stderr, "memtirl-learner: store: %s (continuing without it)\n", rep.rewrite_error.c_str());
    if (rep.id_mark_damaged)
        std::fprintf(stderr, "memtirl-learner: store: %s/model-id had a damaged slot; model ids continue after %lld "
                     "(the highest of the mark %lld and the log %lld)\n", cfg_.store_dir.c_str(),
                     (long long)store_.last_model_id(), (long long)rep.id_from_mark, (long long)rep.id_from_log);
    if (rep.over_capacity)
        std::fprintf(stderr, "memtirl-learner: store holds %zu demonstrations beyond --max-demos %zu; "
                     "they are kept on disk but not loaded\n", rep.over_capacity, cfg_.max_demos);
    if (!cfg_.store_dir.empty())
        std::fprintf(stderr, "memtirl-learner: store %s: %zu demonstrations, %zu models, %zu duplicates skipped\n",
                     store_.log().path().c_str(), rep.demos, rep.models, rep.duplicates);
    if (rep.superseded_models)
        std::fprintf(stderr, "memtirl-learner: store holds %zu models of an earlier message version (another "
                     "learned_model_t fingerprint); they are not served, and their ids are never reused\n",
                     rep.superseded_models);
    if (rep.compacted)
        std::fprintf(stderr, "memtirl-learner: store compacted (%zu models): %llu -> %llu bytes\n",
                     rep.models, (unsigned long long)rep.bytes_before_compaction,
                     (unsigned long long)rep.bytes_after_compaction);
    st_.last_model_id = store_.last_model_id();
    if (!store_.last_model().empty()) {
        // The store read it with the wire check: it decodes.
        memtirl::learned_model_t m{};
        if (m.decode(store_.last_model().data(), 0, int(store_.last_model().size())) ==
            int(store_.last_model().size()))
            last_ok_ = std::move(m);
    }
    if (last_ok_) show_lineage(*last_ok_);
    inc_.every = cfg_.incremental_every;
    inc_.seconds = cfg_.incremental_seconds;
    if (cfg_.incremental) {
        Request r;
        r.method = cfg_.incremental_method;
        r.seed = 1;
        r.incremental = memtirl::learn_request_t::INCREMENTAL_ON;
        incremental_from(r);
    }

    if (!make_pipe(wake_) || mt_signals_install() != 0) {
        std::fprintf(stderr, "memtirl-learner: pipe or signal handlers: %s\n", std::strerror(errno));
        return kExitSystem;
    }

    std::string url = cfg_.lcm_url;
    if (url.empty()) {
        const char *env = std::getenv("LCM_DEFAULT_URL");
        url = env ? env : "udpm://239.255.76.67:7667?ttl=0";
    }
    url_ = with_recv_buf(url, cfg_.recv_buf_size);
    char berr[512];
    if (memtirl_bus_url_check(url_.c_str(), cfg_.multi_host, berr, sizeof berr) != 0) {
        std::fprintf(stderr, "memtirl-learner: %s\n", berr);
        return kExitUsage;
    }
    auth_.reset(memtirl_bus_auth_from_options(cfg_.key_file.empty() ? nullptr : cfg_.key_file.c_str(),
                                              cfg_.no_auth, berr, sizeof berr));
    if (!auth_) {
        std::fprintf(stderr, "memtirl-learner: %s\n", berr);
        return kExitConfig;  // every binary: no key or a refused key file is a configuration error
    }
    memtirl_bus_auth_set_name(auth_.get(), "memtirl-learner");
    if (cfg_.no_auth)
        std::fprintf(stderr, "memtirl-learner: --no-auth: any process on the bus may feed the learner\n");
    lcm_ = std::make_unique<lcm::LCM>(url_);
    if (!lcm_->good()) {
        std::fprintf(stderr, "memtirl-learner: cannot create LCM on %s\n", url_.c_str());
        return kExitLcm;
    }
    // udpm binds its receive socket only on the first subscription, and LCM
    // 1.3.1's C++ subscribe then hands back a Subscription whose C handle is
    // NULL (setQueueCapacity on it segfaulted). Asking for the descriptor
    // binds now and reports the failure.
    if (lcm_->getFileno() < 0) {
        std::fprintf(stderr, "memtirl-learner: cannot receive on %s: LCM could not bind its UDP port\n",
                     url_.c_str());
        return kExitLcm;
    }
    // LCM drops a message when its subscription's queue is full (30 by
    // default): that, not the kernel buffer, is what loses demonstrations in
    // a burst. The queue is bounded and sized for a second of bursts.
    // Every subscription goes through signature verification first.
    auto subscribe = [&](const char *channel, void (*cb)(const lcm::ReceiveBuffer *, const std::string &, Daemon *),
                         int capacity) {
        subs_.push_back(std::make_unique<memtirl::BusSubscription<Daemon>>(auth_.get(), *lcm_, channel, cb, this));
        if (subs_.back()->handle()) lcm_subscription_set_queue_capacity(subs_.back()->handle(), capacity);
    };
    subscribe("DEMONSTRATION", &Daemon::demo_cb, int(cfg_.lcm_queue));
    subscribe("LEARN_REQUEST", &Daemon::request_cb, int(cfg_.max_queue) * 4 + 16);
    if (cfg_.evaluate_labels) subscribe("DEMONSTRATION_LABEL", &Daemon::label_cb, int(cfg_.lcm_queue));
    if (!cfg_.multi_host && memtirl_bus_local_only(url_.c_str(), &local_, berr, sizeof berr) != 0) {
        std::fprintf(stderr, "memtirl-learner: %s\n", berr);
        return kExitLcm;
    }

    st_.state = memtirl::learner_status_t::STATE_IDLE;
    st_.request_id = 0;
    worker_ = std::thread(&Daemon::worker_main, this);
    return kExitOk;
}

void Daemon::close_pipes()
{
    for (int i = 0; i < 2; ++i)
        if (wake_[i] >= 0) {
            close(wake_[i]);
            wake_[i] = -1;
        }
}

void Daemon::note_error(const std::string &text)
{
    mt_log_error(&log_, "%s", text.c_str());
    st_.last_error = mt_log_last(&log_);
}

void Daemon::reject(Reject why, const std::string &text)
{
    switch (why) {
    case Reject::kDecode: ++st_.rejected_decode; break;
    case Reject::kRange: ++st_.rejected_range; break;
    case Reject::kInadmissible: ++st_.rejected_inadmissible; break;
    case Reject::kLength: ++st_.rejected_length; break;
    case Reject::kNonfinite: ++st_.rejected_nonfinite; break;
    case Reject::kSize: ++st_.rejected_size; break;
    case Reject::kRequest: ++st_.rejected_request; break;
    case Reject::kNone: return;
    }
    ++recent_rejects_[static_cast<int>(why)];
    recent_reject_text_ = text;
    st_.last_error = text.substr(0, 400); // log_rejections() prints the summary
}

bool Daemon::accept(const char *channel, const lcm::ReceiveBuffer *rbuf, memtirl_wire_check_fn check)
{
    std::string why;
    const memtirl_wire_reason_t w =
        wire_check(check, static_cast<const uint8_t *>(rbuf->data), rbuf->data_size, &why);
    if (w == MEMTIRL_WIRE_OK) return true;
    memtirl_wire_count(st_.wire_rejected, w);
    reject(reject_of_wire(w), std::string(channel) + ": " + why);
    return false;
}

void Daemon::log_rejections(Clock::time_point now, bool force)
{
    int64_t total = 0;
    for (int64_t n : recent_rejects_) total += n;
    if (total == 0 || (!force && seconds_between(last_reject_log_, now) < 1.0)) return;
    std::string line = "memtirl-learner: dropped " + std::to_string(total) + " message(s) since the last report (";
    bool first = true;
    for (int k = 1; k < kRejectKinds; ++k) {
        if (recent_rejects_[k] == 0) continue;
        line += (first ? "" : ", ") + std::string(reject_name(static_cast<Reject>(k))) + " " +
                std::to_string(recent_rejects_[k]);
        first = false;
        recent_rejects_[k] = 0;
    }
    recent_rejects_[0] = 0;
    line += "); last: " + recent_reject_text_ + "\n";
    std::fputs(line.c_str(), stderr);
    last_reject_log_ = now;
}

void Daemon::refuse(Refusal why, int64_t n, const std::string &text)
{
    switch (why) {
    case kRefusedDisk: st_.refused_disk += n; break;
    case kRefusedFull: st_.refused_full += n; break;
    case kRefusedSenderFull: st_.refused_sender_full += n; break;
    case kRefusedRate: st_.refused_rate += n; break;
    default: return;
    }
    recent_refusals_[why] += n;
    recent_refusal_text_ = text;
    note_error(text);
}

void Daemon::log_refusals(Clock::time_point now, bool force)
{
    int64_t total = 0;
    for (int64_t n : recent_refusals_) total += n;
    if (total == 0 || (!force && seconds_between(last_refusal_log_, now) < 1.0)) return;
    std::string line = "memtirl-learner: refused " + std::to_string(total) +
                       " demonstration(s) since the last report (";
    bool first = true;
    for (int k = 0; k < kRefusalKinds; ++k) {
        if (recent_refusals_[k] == 0) continue;
        line += (first ? "" : ", ") + std::string(kRefusalNames[k]) + " " + std::to_string(recent_refusals_[k]);
        first = false;
        recent_refusals_[k] = 0;
    }
    line += "); last: " + recent_refusal_text_ + "\n";
    std::fputs(line.c_str(), stderr);
    last_refusal_log_ = now;
}

void Daemon::on_demonstration(const lcm::ReceiveBuffer *rbuf, const std::string &)
{
    if (!accept("DEMONSTRATION", rbuf, memtirl_wire_check_demonstration_t)) return;
    const auto *data = static_cast<const uint8_t *>(rbuf->data);
    const size_t len = rbuf->data_size;
    Demo demo;
    std::string why;
    Reject r = parse_demonstration(data, len, &demo, &why, nullptr, demo_mdp());
    if (r != Reject::kNone) {
        reject(r, why);
        return;
    }
    const int64_t id = demo.id, sender = demo.sender;
    if (!limiter_.allow(sender, seconds_between(started_, Clock::now()))) {
        refuse(kRefusedRate, 1, "demo " + std::to_string(id) + ": sender " + std::to_string(sender) +
                                    " is over --sender-rate " + fmt_g(cfg_.sender_rate) + "/s");
        return;
    }
    switch (store_.stage(std::move(demo), data, len)) {
    case StageResult::kStaged: break;
    case StageResult::kDuplicate: ++st_.duplicates_ignored; break;
    case StageResult::kFull:
        refuse(kRefusedFull, 1, "demo " + std::to_string(id) + ": the store already holds --max-demos " +
                                    std::to_string(cfg_.max_demos) + " demonstrations");
        break;
    case StageResult::kQuota:
        refuse(kRefusedFull, 1, "demo " + std::to_string(id) + ": the store file would exceed --max-store-bytes " +
                                    std::to_string(cfg_.max_store_bytes));
        break;
    case StageResult::kSenderFull:
        refuse(kRefusedSenderFull, 1, "demo " + std::to_string(id) + ": sender " + std::to_string(sender) +
                                          " already holds its share (--max-demos-per-sender " +
                                          std::to_string(store_.limits().max_per_sender) + ")");
        break;
    case StageResult::kError: note_error("demo " + std::to_string(id) + ": could not be staged"); break;
    }
}

void Daemon::on_label(const lcm::ReceiveBuffer *rbuf, const std::string &)
{
    if (!accept("DEMONSTRATION_LABEL", rbuf, memtirl_wire_check_demonstration_label_t)) return;
    Label msg;
    std::string why;
    Reject r = parse_label(static_cast<const uint8_t *>(rbuf->data), rbuf->data_size, &msg, &why);
    if (r != Reject::kNone) {
        reject(r, why);
        return;
    }
    if (msg.behaviour < 0 || (!experts_.empty() && msg.behaviour >= int(experts_.size()))) {
        reject(Reject::kRange, "label of demo " + std::to_string(msg.demo_id) + ": behaviour " +
                                   std::to_string(msg.behaviour) + " is not in --experts");
        return;
    }
    if (labels_.size() >= cfg_.max_demos && !labels_.count(msg.demo_id)) return; // bounded; evaluation only
    labels_[msg.demo_id] = msg.behaviour;
}

void Daemon::on_request(const lcm::ReceiveBuffer *rbuf, const std::string &)
{
    const auto *data = static_cast<const uint8_t *>(rbuf->data);
    Request req;
    std::string why;
    bool ok = accept("LEARN_REQUEST", rbuf, memtirl_wire_check_learn_request_t);
    if (ok) {
        const Reject r = parse_request(data, rbuf->data_size, &req, &why);
        ok = r == Reject::kNone;
        if (!ok) reject(r, why);
    }
    if (!ok) {
        // Answer whatever can be answered, so that a waiting client fails
        // fast with the reason instead of waiting out its timeout.
        Request failed;
        if (peek_request_id(data, rbuf->data_size, &failed.request_id))
            reply_failed(failed, "refused: " + st_.last_error);
        return;
    }
    if (!ml::make_method(req.method)) {
        std::string names;
        for (const auto &n : ml::method_names()) names += (names.empty() ? "" : ", ") + n;
        reject(Reject::kRequest, "request " + std::to_string(req.request_id) + ": unknown method '" +
                                     req.method + "' (known: " + names + ")");
        reply_failed(req, st_.last_error);
        return;
    }
    if (running_ && req.if_busy == memtirl::learn_request_t::IF_BUSY_CANCEL_RUNNING) {
        cancel_.store(true);
        queue_.push_front(req);
        if (queue_.size() > cfg_.max_queue) {
            Request dropped = queue_.back();
            queue_.pop_back();
            reject(Reject::kRequest, "request " + std::to_string(dropped.request_id) +
                                         ": dropped, the queue is full");
            reply_failed(dropped, "the request queue is full (" + std::to_string(cfg_.max_queue) + ")");
        }
    } else if (queue_.size() >= cfg_.max_queue) {
        reject(Reject::kRequest, "request " + std::to_string(req.request_id) + ": the queue is full");
        reply_failed(req, "the request queue is full (" + std::to_string(cfg_.max_queue) + ")");
        return;
    } else {
        queue_.push_back(req);
    }
    if (req.incremental == memtirl::learn_request_t::INCREMENTAL_ON) incremental_from(req);
    else if (req.incremental == memtirl::learn_request_t::INCREMENTAL_OFF) inc_.on = false;
    if (cfg_.verbose)
        std::fprintf(stderr, "memtirl-learner: request %lld (%s) queued\n", (long long)req.request_id,
                     req.method.c_str());
}

void Daemon::incremental_from(const Request &req)
{
    inc_.on = true;
    inc_.req = req;
    inc_.req.incremental = memtirl::learn_request_t::INCREMENTAL_KEEP;
    inc_.req.if_busy = memtirl::learn_request_t::IF_BUSY_QUEUE;
    inc_.req.automatic = true;
    inc_.every = req.incremental_every > 0 ? req.incremental_every : cfg_.incremental_every;
    inc_.seconds = req.incremental_seconds > 0 ? req.incremental_seconds : cfg_.incremental_seconds;
    inc_.last = Clock::now();
}

void Daemon::show_lineage(const memtirl::learned_model_t &m)
{
    st_.parent_model_id = m.parent_model_id;
    st_.last_update = m.update;
    st_.demos_added = m.demos_added;
    st_.demos_moved = m.demos_moved;
    st_.max_weight_change = m.max_weight_change;
    st_.policy_states_changed = m.policy_states_changed;
    st_.behaviours_added = m.behaviours_added;
    st_.behaviours_removed = m.behaviours_removed;
}

int64_t Daemon::demos_since_model() const
{
    // The store only appends, and a run learns from every demonstration held
    // when it starts: the last model saw the first num_demos of them.
    const int64_t held = int64_t(store_.demos().size());
    return std::max<int64_t>(0, held - (last_ok_ ? last_ok_->num_demos : 0));
}

void Daemon::maybe_incremental(Clock::time_point now)
{
    // Requests first; one update at a time. Counting from the last dispatch
    // (not the last model) keeps a failing update from being retried at once.
    if (!inc_.on || running_ || !queue_.empty()) return;
    const int64_t held = int64_t(store_.demos().size());
    const int64_t fresh = std::min(demos_since_model(), held - int64_t(inc_.held_at_last));
    if (!update_due(fresh, inc_.every, seconds_between(inc_.last, now), inc_.seconds)) return;
    queue_.push_back(inc_.req);
    inc_.last = now;
    inc_.held_at_last = size_t(held);
}

void Daemon::commit_batch()
{
    const size_t n = store_.pending();
    if (n == 0) return;
    auto c = store_.commit();
    if (!c) {
        // Counted and logged at a bounded rate: a full disk fails every commit.
        io_error_ = true;
        refuse(kRefusedDisk, int64_t(n), "store: " + c.error() + " (" + std::to_string(n) +
                                             " demonstrations not accepted)");
        return;
    }
    io_error_ = false;
    st_.demonstrations_accepted += int64_t(*c);
}

void Daemon::publish_status(Clock::time_point now)
{
    st_.utime = wall_utime();
    st_.seq = status_seq_++;
    st_.uptime = seconds_between(started_, now);
    st_.state = io_error_ ? memtirl::learner_status_t::STATE_ERROR
                          : running_ ? memtirl::learner_status_t::STATE_LEARNING
                                     : memtirl::learner_status_t::STATE_IDLE;
    st_.queued_requests = static_cast<int32_t>(queue_.size());
    st_.demonstrations_held = static_cast<int32_t>(store_.demos().size());
    using LS = memtirl::learner_status_t;
    st_.store_state = !store_.persistent() ? LS::STORE_MEMORY
                      : io_error_          ? LS::STORE_FAILING
                      : store_.degraded()  ? LS::STORE_DEGRADED
                                           : LS::STORE_OK;
    st_.store_bytes = int64_t(store_.log().size());
    st_.store_lost_records = int64_t(store_.lost_records());
    st_.store_damaged_bytes = int64_t(store_.damaged_bytes());
    st_.store_cut_bytes = int64_t(cut_bytes_at_start_);
    st_.senders_tracked = int32_t(limiter_.tracked());
    st_.incremental = inc_.on ? 1 : 0;
    st_.incremental_every = inc_.every;
    st_.incremental_seconds = inc_.seconds;
    st_.demos_since_model = int32_t(demos_since_model());
    st_.incremental_updates = inc_.updates;
    const memtirl_auth_counters_t ac = memtirl_bus_auth_counters(auth_.get());
    st_.auth_accepted = ac.accepted;
    st_.auth_unsigned = ac.unsigned_msgs;
    st_.auth_bad_mac = ac.bad_mac;
    st_.auth_replayed = ac.replayed;
    st_.auth_unknown_version = ac.unknown_version;
    st_.local_only_dropped = memtirl_bus_local_dropped(&local_);
    memtirl::bus_publish(auth_.get(), *lcm_, "LEARNER_STATUS", st_);
}

void Daemon::reply_failed(const Request &req, const std::string &why)
{
    // A request that never ran gets an answer so that a waiting client can
    // stop waiting; it is no model, so it has id 0 and is not stored.
    memtirl::learned_model_t m{};
    m.utime = wall_utime();
    m.seq = model_seq_++;
    m.model_id = 0;
    m.request_id = req.request_id;
    m.method = req.method;
    m.status = memtirl::learned_model_t::STATUS_FAILED;
    m.error = why;
    m.iterations = 0;
    m.seconds = 0;
    m.objective = 0;
    m.has_ile = 0;
    m.ile = 0;
    m.ile_pct = 0;
    m.num_behaviours = 0;
    m.num_demos = 0;
    memtirl::bus_publish(auth_.get(), *lcm_, "LEARNED_MODEL", m);
}

void Daemon::maybe_dispatch()
{
    if (running_ || queue_.empty()) return;
    Request req = queue_.front();
    queue_.pop_front();
    const auto &demos = store_.demos();
    if (demos.empty()) {
        reply_failed(req, "no demonstrations held");
        note_error("request " + std::to_string(req.request_id) + ": no demonstrations held");
        return;
    }
    Job job;
    job.request = req;
    job.demos.reserve(demos.size());
    job.demo_ids.reserve(demos.size());
    bool all_labelled = !experts_.empty() && cfg_.evaluate_labels;
    for (const Demo &d : demos) {
        ml::Trajectory t;
        t.id = d.id;
        t.states.assign(d.states.begin(), d.states.end());
        t.actions.assign(d.actions.begin(), d.actions.end());
        job.demos.push_back(std::move(t));
        job.demo_ids.push_back(d.id);
        if (all_labelled) {
            auto it = labels_.find(d.id);
            if (it == labels_.end()) all_labelled = false;
            else job.labels.push_back(it->second);
        }
    }
    if (!all_labelled) job.labels.clear();
    job.parent = last_ok_;
    if (req.automatic || req.incremental == memtirl::learn_request_t::INCREMENTAL_ON) {
        inc_.held_at_last = std::max(inc_.held_at_last, demos.size());
        const bool warm = last_ok_ && req.method == "memtirl" && last_ok_->method == "memtirl" &&
                          last_ok_->num_behaviours > 0;
        job.update = warm ? memtirl::learned_model_t::UPDATE_WARM : memtirl::learned_model_t::UPDATE_COLD;
        // The removal moves cost about as much as the rest of an update; they
        // run whenever the update changes the clustering and, to catch a
        // behaviour whose evidence faded slowly, on every kRemovalEvery-th one.
        if (warm) job.removal_moves = inc_.warm_dispatched++ % kRemovalEvery == 0;
    }
    cancel_.store(false);
    running_ = true;
    running_req_ = req;
    st_.request_id = req.request_id;
    st_.method = req.method;
    st_.iteration = 0;
    st_.objective = 0;
    st_.gradient_norm = 0;
    st_.clusters = 0;
    st_.progress = 0;
    {
        std::lock_guard<std::mutex> lock(mu_);
        job_ = std::move(job);
        progress_ = ml::Progress{};
        progress_new_ = false;
    }
    cv_.notify_one();
    if (cfg_.verbose)
        std::fprintf(stderr, "memtirl-learner: request %lld: %s on %zu demonstrations\n",
                     (long long)req.request_id, req.method.c_str(), demos.size());
}

bool Daemon::publish_model(memtirl::learned_model_t &m, double *store_s, std::string *why)
{
    // The id is recorded in DIR/model-id before anything uses it: if the
    // model record is lost later, the id still never comes back.
    const auto t0 = Clock::now();
    auto id = store_.reserve_model_id();
    if (!id) {
        *why = "store: no model id could be recorded: " + id.error();
        *store_s = seconds_between(t0, Clock::now());
        return false;
    }
    m.model_id = *id;
    m.utime = wall_utime();
    m.seq = model_seq_++;
    std::vector<uint8_t> buf(size_t(m.getEncodedSize()));
    m.encode(buf.data(), 0, int(buf.size()));
    Status s = store_.append_model(buf.data(), buf.size(), m.model_id,
                                   m.status == memtirl::learned_model_t::STATUS_OK);
    *store_s = seconds_between(t0, Clock::now());
    if (!s) {
        *why = "store: model " + std::to_string(m.model_id) + " not stored (its id is retired): " + s.message();
        return false;
    }
    // Only now, durable, may anyone see it.
    memtirl::bus_publish_raw(auth_.get(), *lcm_, "LEARNED_MODEL", buf.data(), buf.size());
    ++st_.models_published;
    st_.last_model_id = m.model_id;
    return true;
}

void Daemon::model_not_stored(const JobResult &r, const std::string &why)
{
    io_error_ = true;
    ++st_.models_not_stored;
    note_error("request " + std::to_string(r.request.request_id) + ": " + why);
    std::fprintf(stderr, "memtirl-learner: %s\n", st_.last_error.c_str());
    reply_failed(r.request, why);
}

void Daemon::finish(JobResult &&r)
{
    running_ = false;
    memtirl::learned_model_t &m = r.model;
    if (r.nonfinite) reject(Reject::kNonfinite, "request " + std::to_string(r.request.request_id) +
                                                    ": learning produced NaN or Inf");
    const auto picked_up = Clock::now();
    double store_s = 0;
    std::string why;
    if (!publish_model(m, &store_s, &why)) {
        model_not_stored(r, why);
        return;
    }
    io_error_ = false;
    show_lineage(m);
    if (m.status == memtirl::learned_model_t::STATUS_OK) {
        if (r.request.automatic) ++inc_.updates;
        last_ok_ = m;
    }
    const double ms = seconds_between(r.learning_ended, Clock::now()) * 1e3;
    std::fprintf(stderr,
                 "memtirl-learner: request %lld: model %lld (%s, %d behaviours, status %d) "
                 "published %.3f ms after learning ended (convert %.3f, ILE %.3f, hand-over %.3f, "
                 "store %.3f ms)\n",
                 (long long)r.request.request_id, (long long)m.model_id, m.method.c_str(),
                 m.num_behaviours, int(m.status), ms,
                 seconds_between(r.learning_ended, r.converted) * 1e3,
                 seconds_between(r.converted, r.evaluated) * 1e3,
                 seconds_between(r.evaluated, picked_up) * 1e3, store_s * 1e3);
    if (m.status != memtirl::learned_model_t::STATUS_OK) note_error("request " + std::to_string(r.request.request_id) + ": " + m.error);
    st_.progress = m.status == memtirl::learned_model_t::STATUS_OK ? 1.0 : st_.progress;
    if (m.status == memtirl::learned_model_t::STATUS_OK) {
        // The last progress report describes the last iterate the method
        // looked at (a restart, a cluster count later pruned), not the model
        // it answered with: status shows the model.
        st_.iteration = m.iterations;
        st_.objective = m.objective;
        st_.clusters = m.num_behaviours;
    }
}

void Daemon::handle_worker_events(Clock::time_point now)
{
    drain_fd(wake_[0]);
    std::optional<JobResult> done;
    bool fresh = false;
    {
        std::lock_guard<std::mutex> lock(mu_);
        if (progress_new_) {
            st_.iteration = progress_.iteration;
            st_.objective = progress_.objective;
            st_.gradient_norm = progress_.gradient_norm;
            st_.clusters = progress_.clusters;
            st_.progress = std::clamp(progress_.progress, 0.0, 1.0);
            progress_new_ = false;
            fresh = true;
        }
        if (result_) {
            done = std::move(result_);
            result_.reset();
        }
    }
    if (done) {
        finish(std::move(*done));
        publish_status(now);
        last_progress_status_ = now;
        return;
    }
    if (fresh && cfg_.progress_hz > 0 && seconds_between(last_progress_status_, now) >= 1.0 / cfg_.progress_hz) {
        publish_status(now);
        last_progress_status_ = now;
    }
}

void Daemon::worker_main()
{
    for (;;) {
        Job job;
        {
            std::unique_lock<std::mutex> lock(mu_);
            cv_.wait(lock, [&] { return quit_ || job_.has_value(); });
            if (quit_) {
                worker_exited_ = true;
                exited_cv_.notify_all();
                return;
            }
            job = std::move(*job_);
            job_.reset();
        }
        JobResult r = run_job(job);
        {
            std::lock_guard<std::mutex> lock(mu_);
            result_ = std::move(r);
            if (quit_) {
                worker_exited_ = true;
                exited_cv_.notify_all();
                return;
            }
        }
        const char c = 'r';
        ssize_t ignored = write(wake_[1], &c, 1);
        (void)ignored;
    }
}

JobResult Daemon::run_job(Job &job)
{
    JobResult r;
    r.request = job.request;
    memtirl::learned_model_t &m = r.model;
    m.request_id = job.request.request_id;
    m.method = job.request.method;
    m.status = memtirl::learned_model_t::STATUS_FAILED;
    m.iterations = 0;
    m.seconds = 0;
    m.objective = 0;
    m.has_ile = 0;
    m.ile = 0;
    m.ile_pct = 0;
    m.num_behaviours = 0;
    m.num_demos = 0;

    auto method = ml::make_method(job.request.method);
    const auto t0 = Clock::now();
    if (!method) {
        m.error = "unknown method " + job.request.method;
        r.learning_ended = r.converted = r.evaluated = Clock::now();
        return r;
    }
    ml::MethodOptions opt;
    opt.seed = static_cast<uint64_t>(job.request.seed);
    if (job.request.max_clusters > 0) opt.max_clusters = job.request.max_clusters;
    opt.max_iterations = job.request.max_iterations;
    auto progress = [this](const ml::Progress &p) {
        {
            std::lock_guard<std::mutex> lock(mu_);
            progress_ = p;
            progress_new_ = true;
        }
        const char c = 'p';
        ssize_t ignored = write(wake_[1], &c, 1); // a full pipe already means "wake up"
        (void)ignored;
        return !cancel_.load();
    };
    ml::MemtirlWarmStart warm;
    if (job.update == memtirl::learned_model_t::UPDATE_WARM) warm = warm_start_from(*job.parent, job.demo_ids);
    warm.removal_moves = job.removal_moves;
    ml::Expected<ml::MultiTaskResult> res = Status::invalid("not run");
    if (warm.theta.size() > 0) {
        auto mo = ml::memtirl_options_from(opt);
        res = mo ? ml::memtirl_learn_warm(mdp_, job.demos, *mo, warm, progress) : ml::Expected<ml::MultiTaskResult>(mo.status());
    } else {
        if (job.update == memtirl::learned_model_t::UPDATE_WARM) job.update = memtirl::learned_model_t::UPDATE_COLD;
        res = method->learn(mdp_, job.demos, opt, progress);
    }
    r.learning_ended = Clock::now();
    m.update = job.update;
    m.parent_model_id = job.parent ? job.parent->model_id : 0;
    r.converted = r.evaluated = r.learning_ended;
    m.seconds = seconds_between(t0, r.learning_ended);
    if (!res) {
        m.status = res.status().code() == ml::ErrorCode::kCancelled
                       ? memtirl::learned_model_t::STATUS_CANCELLED
                       : memtirl::learned_model_t::STATUS_FAILED;
        m.error = res.error();
        return r;
    }
    auto model = ml::model_from_result(mdp_, *res, job.demo_ids);
    r.converted = r.evaluated = Clock::now();
    if (!model) {
        m.error = "converting the result: " + model.error();
        return r;
    }
    const double seconds = m.seconds;
    m = std::move(*model);
    m.request_id = job.request.request_id;
    m.method = job.request.method;
    m.seconds = seconds;
    m.update = job.update;
    if (job.parent) set_change(m, compare_models(*job.parent, m));
    bool finite = std::isfinite(m.objective);
    for (const auto &b : m.behaviours)
        for (double w : b.weights) finite = finite && std::isfinite(w);
    if (!finite) {
        r.nonfinite = true;
        m.status = memtirl::learned_model_t::STATUS_FAILED;
        m.error = "learning produced NaN or Inf";
        return r;
    }
    m.has_ile = 0;
    if (!job.labels.empty() && !experts_.empty()) {
        std::vector<Eigen::VectorXd> truth, learned;
        for (const auto &e : experts_) truth.push_back(e.theta);
        for (const auto &b : res->behaviours) learned.push_back(b.theta);
        auto ile = ml::mean_inverse_learning_error(mdp_, truth, job.labels, learned, res->assignment);
        if (ile && std::isfinite(ile->ile)) {
            m.has_ile = 1;
            m.ile = ile->ile;
            m.ile_pct = ile->ile_pct;
        }
        r.evaluated = Clock::now();
    }
    return r;
}

void Daemon::shutdown_worker()
{
    if (!worker_.joinable()) return;
    cancel_.store(true);
    bool exited;
    {
        std::unique_lock<std::mutex> lock(mu_);
        quit_ = true;
        cv_.notify_one();
        // A learner checks the cancel flag only at its progress callback; one
        // iteration on many demonstrations can take longer than the one
        // second a shutdown may take.
        exited = exited_cv_.wait_for(lock, std::chrono::milliseconds(kWorkerStopMs),
                                     [&] { return worker_exited_; });
    }
    if (exited) {
        worker_.join();
        return;
    }
    // Every store write happens on this thread and is complete; the worker
    // only reads memory, so leaving it behind loses nothing.
    std::fprintf(stderr, "memtirl-learner: the learning thread did not stop within %d ms; exiting without it\n",
                 kWorkerStopMs);
    std::fflush(stderr);
    std::_Exit(kExitOk);
}

int Daemon::run()
{
    int rc = init();
    if (rc != kExitOk) return rc;
    const int lcm_fd = lcm_->getFileno();
    const double period = 1.0 / std::max(cfg_.status_hz, 1e-3);
    auto now = Clock::now();
    publish_status(now);
    auto next_status = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    const bool serve = !store_.last_model().empty();
    if (serve) {
        // Serve the last model right away; its stored bytes are re-sent as they are.
        memtirl::bus_publish_raw(auth_.get(), *lcm_, "LEARNED_MODEL", store_.last_model().data(), store_.last_model().size());
        std::fprintf(stderr, "memtirl-learner: re-published model %lld from the store\n",
                     (long long)store_.last_model_id());
    }
    auto next_republish = now + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(cfg_.republish_s));
    bool stop = false;
    while (!stop) {
        now = Clock::now();
        auto until = next_status;
        if (cfg_.republish_s > 0 && next_republish < until) until = next_republish;
        int timeout_ms = 0;
        if (until > now)
            timeout_ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count()) + 1;
        struct pollfd fds[3] = {{lcm_fd, POLLIN, 0}, {wake_[0], POLLIN, 0}, {mt_signals_fd(), POLLIN, 0}};
        int n = poll(fds, 3, timeout_ms);
        if (n < 0 && errno != EINTR) {
            std::fprintf(stderr, "memtirl-learner: poll: %s\n", std::strerror(errno));
            break;
        }
        if (n > 0 && (fds[2].revents & POLLIN)) stop = true;
        if (n > 0 && (fds[0].revents & POLLIN)) {
            // Group commit: take every message that is ready (bounded), then one fdatasync.
            size_t handled = 0;
            while (handled < cfg_.max_batch) {
                if (lcm_->handleTimeout(0) <= 0) break;
                ++handled;
            }
            commit_batch();
        }
        now = Clock::now();
        if (n > 0 && (fds[1].revents & POLLIN)) handle_worker_events(now);
        if (!stop) {
            maybe_incremental(now);
            maybe_dispatch();
        }
        if (now >= next_status) {
            publish_status(now);
            log_rejections(now, false);
            log_refusals(now, false);
            next_status += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
            if (next_status < now) next_status = now; // after a stall, do not burst
        }
        if (cfg_.republish_s > 0 && now >= next_republish) {
            if (!store_.last_model().empty())
                memtirl::bus_publish_raw(auth_.get(), *lcm_, "LEARNED_MODEL", store_.last_model().data(), store_.last_model().size());
            next_republish = now + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(cfg_.republish_s));
        }
    }
    commit_batch();
    log_rejections(Clock::now(), true);
    log_refusals(Clock::now(), true);
    mt_log_flush(&log_);
    std::fprintf(stderr, "memtirl-learner: exiting (%lld demonstrations accepted, %zu held)\n",
                 (long long)st_.demonstrations_accepted, store_.demos().size());
    shutdown_worker();
    return kExitOk;
}

} // namespace

int run_daemon(const DaemonConfig &config)
{
    Daemon d(config);
    return d.run();
}

} // namespace memtirl::daemon
