// learner_test_tool: the integration tests' and the benchmark's side of the
// wire for memtirl-learner. Each subcommand is one self-checking step:
//
//   publish      sample demonstrations from the expert behaviours and publish them
//   publish-file publish the demonstrations of a memtirl-trajectories file (any MDP)
//   garbage      interleave malformed messages with valid ones; check the counters
//   wait-status  wait for a LEARNER_STATUS that satisfies conditions
//   wait-model   wait for a LEARNED_MODEL and check it
//   status-rate  check that status arrives at the expected rate while learning
//   watch-status record the latest counts of every status into a file
//   ingest       publish at a rate and measure how fast the daemon accepts
//   send-raw     publish raw bytes (a type's fingerprint + hex) on a channel
//   watch-models append every LEARNED_MODEL heard (id, utime, request, status, lineage) to a file
//   check-models check such a file: no model_id names two different models
//
// Exit 0 when the check holds, 1 when it does not, 2 on bad usage or setup.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "memtirl/bus_lcm.hpp"
#include "memtirl/demonstration_label_t.hpp"
#include "memtirl/demonstration_t.hpp"
#include "memtirl/learn_request_t.hpp"
#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"
#include "memtirl/learner_status_t.hpp"
#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"
#include "memtirl/wire_check.h"

namespace ml = memtirl::learner;
using Clock = std::chrono::steady_clock;

namespace {

/** The bus key of the tests ($MEMTIRL_KEY_FILE, as for the processes); exits if none. */
memtirl_bus_auth_t *g_auth()
{
    static memtirl::BusAuthPtr a = [] {
        char err[512];
        memtirl::BusAuthPtr p(memtirl_bus_auth_from_options(nullptr, 0, err, sizeof err));
        if (!p) {
            std::fprintf(stderr, "learner_test_tool: %s\n", err);
            std::exit(2);
        }
        return p;
    }();
    return a.get();
}

struct Args {
    std::map<std::string, std::string> kv;
    bool has(const std::string &k) const { return kv.count(k) != 0; }
    std::string str(const std::string &k, const std::string &d = "") const
    {
        auto it = kv.find(k);
        return it == kv.end() ? d : it->second;
    }
    double num(const std::string &k, double d) const
    {
        auto it = kv.find(k);
        return it == kv.end() ? d : std::strtod(it->second.c_str(), nullptr);
    }
};

Args parse(int argc, char **argv)
{
    Args a;
    for (int i = 0; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) != 0) continue;
        s = s.substr(2);
        if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) a.kv[s] = argv[++i];
        else a.kv[s] = "1";
    }
    return a;
}

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int64_t wall_utime()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string url_of(const Args &a)
{
    std::string u = a.str("url");
    if (u.empty()) {
        const char *e = std::getenv("LCM_DEFAULT_URL");
        u = e ? e : "";
    }
    if (u.rfind("udpm://", 0) == 0 && u.find("recv_buf_size") == std::string::npos)
        u += std::string(u.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=4194304";
    return u;
}

bool pump(lcm::LCM &lcm, int ms)
{
    struct pollfd p = {lcm.getFileno(), POLLIN, 0};
    int n = poll(&p, 1, ms);
    if (n > 0 && (p.revents & POLLIN)) {
        if (lcm.handle() != 0) return false;
        while (lcm.handleTimeout(0) > 0) {
        }
    }
    return n >= 0 || errno == EINTR;
}

/** Expert policy tables and a sampler of labelled demonstrations. */
struct Sampler {
    std::vector<std::vector<double>> policies; // S x A each
    std::vector<double> start;
    int steps = 50;
    int64_t sender = 1;
    om_rng_t rng;

    bool init(const Args &a)
    {
        auto experts = ml::load_behaviours(a.str("experts"));
        if (!experts) {
            std::fprintf(stderr, "experts: %s\n", experts.error().c_str());
            return false;
        }
        int mode = om_start_mode_from_name(a.str("start", om_start_mode_name(OM_START_DEFAULT)).c_str());
        if (mode < 0) return false;
        auto mdp = ml::onion_mdp(mode);
        if (!mdp) return false;
        auto model = ml::expert_model(*mdp, *experts);
        if (!model) {
            std::fprintf(stderr, "expert model: %s\n", model.error().c_str());
            return false;
        }
        for (const auto &b : model->behaviours) {
            std::vector<double> p(size_t(OM_NUM_STATES) * OM_NUM_ACTIONS);
            om_policy_from_table(b.policy.data(), p.data());
            policies.push_back(std::move(p));
        }
        start.resize(OM_NUM_STATES);
        om_start_distribution(mode, start.data());
        steps = int(a.num("steps", 50));
        sender = int64_t(a.num("sender", 1));
        om_rng_seed(&rng, uint64_t(a.num("seed", 1)));
        return true;
    }

    memtirl::demonstration_t sample(int64_t id, int behaviour)
    {
        memtirl::demonstration_t m;
        m.utime = wall_utime();
        m.seq = id;
        m.demo_id = id;
        m.mdp_num_states = OM_NUM_STATES;
        std::vector<int32_t> s(static_cast<size_t>(steps) + 1), act(static_cast<size_t>(steps));
        int s0 = om_rng_categorical(&rng, start.data(), OM_NUM_STATES);
        om_sample_trajectory(policies[size_t(behaviour)].data(), s0, steps, &rng, s.data(), act.data());
        m.num_actions = steps;
        m.num_states = steps + 1;
        m.actions.assign(act.begin(), act.end());
        m.states.assign(s.begin(), s.end());
        m.sender_id = sender;
        return m;
    }
};

void pace(Clock::time_point t0, long i, double rate)
{
    if (rate <= 0) return;
    auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(i / rate));
    if (due > Clock::now()) std::this_thread::sleep_until(due);
}

int cmd_publish(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    Sampler smp;
    if (!lcm.good() || !smp.init(a)) return 2;
    const long n = long(a.num("n", 64));
    const int64_t first = int64_t(a.num("first-id", 1));
    const double rate = a.num("rate", 2000);
    const bool labels = a.has("labels");
    const int B = int(smp.policies.size());
    // --only B: every demonstration from behaviour B of --experts (a behaviour
    // that appears mid-stream), labelled B.
    const int only = int(a.num("only", -1));
    if (only >= B) return 2;
    // N/B per behaviour, shuffled so the order says nothing about the label.
    std::vector<int> who(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) who[size_t(i)] = only >= 0 ? only : int(i % B);
    for (long i = n - 1; i > 0; --i) std::swap(who[size_t(i)], who[om_rng_below(&smp.rng, uint32_t(i + 1))]);
    const auto t0 = Clock::now();
    for (long i = 0; i < n; ++i) {
        pace(t0, i, rate);
        auto m = smp.sample(first + i, who[size_t(i)]);
        if (labels) {
            memtirl::demonstration_label_t l;
            l.utime = m.utime;
            l.seq = i;
            l.demo_id = m.demo_id;
            l.behaviour = who[size_t(i)];
            l.behaviour_name = "";
            memtirl::bus_publish(g_auth(), lcm, "DEMONSTRATION_LABEL", l);
        }
        memtirl::bus_publish(g_auth(), lcm, "DEMONSTRATION", m);
    }
    std::printf("published %ld demonstrations (ids %lld..%lld) in %.3f s\n", n, (long long)first,
                (long long)(first + n - 1), since(t0));
    return 0;
}

// --demos FILE (memtirl-trajectories) --mdp-states S [--labels] [--first-id I]:
// publishes each trajectory unchecked (the daemon is the one to check it),
// with its file label as DEMONSTRATION_LABEL when --labels is given.
int cmd_publish_file(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    auto demos = ml::load_trajectories(a.str("demos"));
    if (!demos) {
        std::fprintf(stderr, "publish-file: %s\n", demos.error().c_str());
        return 2;
    }
    const int64_t first = int64_t(a.num("first-id", 1));
    const int32_t mdp_states = int32_t(a.num("mdp-states", OM_NUM_STATES));
    int64_t id = first;
    for (const ml::Trajectory &t : *demos) {
        memtirl::demonstration_t m;
        m.utime = wall_utime();
        m.seq = id;
        m.demo_id = id;
        m.mdp_num_states = mdp_states;
        m.num_actions = int32_t(t.actions.size());
        m.num_states = int32_t(t.states.size());
        m.actions.assign(t.actions.begin(), t.actions.end());
        m.states.assign(t.states.begin(), t.states.end());
        m.sender_id = 1;
        if (a.has("labels") && t.label >= 0) {
            memtirl::demonstration_label_t l;
            l.utime = m.utime;
            l.seq = id;
            l.demo_id = id;
            l.behaviour = t.label;
            l.behaviour_name = "";
            memtirl::bus_publish(g_auth(), lcm, "DEMONSTRATION_LABEL", l);
        }
        memtirl::bus_publish(g_auth(), lcm, "DEMONSTRATION", m);
        ++id;
    }
    std::printf("published %zu demonstrations (ids %lld..%lld)\n", demos->size(), (long long)first,
                (long long)(id - 1));
    return 0;
}

struct StatusWatch {
    std::optional<memtirl::learner_status_t> last;
    std::vector<std::pair<double, memtirl::learner_status_t>> all; // (time, status), bounded by caller
    bool keep = false;
    Clock::time_point t0 = Clock::now();
    // Plain function: LCM's member subscriptions break under -fsanitize=vptr.
    // Raw, so that forged statuses on the bus are checked before decoding.
    static void cb(const lcm::ReceiveBuffer *r, const std::string &, StatusWatch *w)
    {
        memtirl::learner_status_t m;
        if (memtirl_wire_check_learner_status_t(static_cast<const uint8_t *>(r->data), r->data_size, nullptr) !=
                MEMTIRL_WIRE_OK ||
            m.decode(r->data, 0, int(r->data_size)) != int(r->data_size))
            return;
        w->last = m;
        if (w->keep && w->all.size() < 100000) w->all.emplace_back(since(w->t0), m);
    }
};

void print_status(const memtirl::learner_status_t &s)
{
    std::printf("state=%d held=%d accepted=%lld duplicates=%lld models=%lld last_model=%lld "
                "decode=%lld range=%lld inadmissible=%lld length=%lld nonfinite=%lld size=%lld "
                "request=%lld queued=%d progress=%.3f store_state=%d store_bytes=%lld lost=%lld "
                "damaged_bytes=%lld cut_bytes=%lld refused_disk=%lld refused_full=%lld "
                "refused_sender=%lld refused_rate=%lld not_stored=%lld senders=%d last_error=\"%s\"\n",
                s.state, s.demonstrations_held, (long long)s.demonstrations_accepted,
                (long long)s.duplicates_ignored, (long long)s.models_published,
                (long long)s.last_model_id, (long long)s.rejected_decode,
                (long long)s.rejected_range, (long long)s.rejected_inadmissible,
                (long long)s.rejected_length, (long long)s.rejected_nonfinite,
                (long long)s.rejected_size, (long long)s.rejected_request, s.queued_requests,
                s.progress, s.store_state, (long long)s.store_bytes, (long long)s.store_lost_records,
                (long long)s.store_damaged_bytes, (long long)s.store_cut_bytes, (long long)s.refused_disk,
                (long long)s.refused_full, (long long)s.refused_sender_full, (long long)s.refused_rate,
                (long long)s.models_not_stored, s.senders_tracked, s.last_error.c_str());
}

int cmd_wait_status(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    StatusWatch w;
    memtirl::BusSubscription<StatusWatch> status_sub(g_auth(), lcm, "LEARNER_STATUS", &StatusWatch::cb, &w);
    const double timeout = a.num("timeout", 10);
    const long held = long(a.num("held", -1));
    const long models = long(a.num("models", -1));
    const std::string state = a.str("state");
    const std::string error_has = a.str("error-contains");
    const auto t0 = Clock::now();
    while (since(t0) < timeout) {
        if (!pump(lcm, 100)) return 2;
        if (!w.last) continue;
        const auto &s = *w.last;
        bool ok = true;
        if (held >= 0 && s.demonstrations_held != held) ok = false;
        if (models >= 0 && s.models_published < models) ok = false;
        if (state == "learning" && s.state != memtirl::learner_status_t::STATE_LEARNING) ok = false;
        if (state == "idle" && s.state != memtirl::learner_status_t::STATE_IDLE) ok = false;
        if (!error_has.empty() && s.last_error.find(error_has) == std::string::npos) ok = false;
        // --wire-<reason> N: exactly N refusals of that reason.
        for (int k = 0; k < MEMTIRL_WIRE_NUM_COUNTERS; ++k) {
            const std::string key = std::string("wire-") +
                                    memtirl_wire_reason_name(static_cast<memtirl_wire_reason_t>(k + 1));
            if (a.has(key) && s.wire_rejected[k] != int64_t(a.num(key, 0))) ok = false;
        }
        if (a.has("rejected-request") && s.rejected_request != int64_t(a.num("rejected-request", 0))) ok = false;
        // Store conditions: --store-state NAME, and --min-FIELD N for the counters.
        static const char *const kStoreStates[] = {"ok", "degraded", "failing", "memory"};
        if (a.has("store-state") && a.str("store-state") != kStoreStates[std::clamp<int>(s.store_state, 0, 3)]) ok = false;
        const std::pair<const char *, int64_t> mins[] = {
            {"min-lost", s.store_lost_records}, {"min-refused-disk", s.refused_disk},
            {"min-refused-full", s.refused_full}, {"min-refused-sender", s.refused_sender_full},
            {"min-refused-rate", s.refused_rate}, {"min-not-stored", s.models_not_stored},
            {"min-last-model", s.last_model_id}, {"min-held", s.demonstrations_held},
            {"min-accepted", s.demonstrations_accepted}, {"min-rejected-range", s.rejected_range},
            {"min-rejected-inadmissible", s.rejected_inadmissible}};
        for (const auto &mn : mins)
            if (a.has(mn.first) && mn.second < int64_t(a.num(mn.first, 0))) ok = false;
        if (ok) {
            print_status(s);
            return 0;
        }
        w.last.reset();
    }
    std::fprintf(stderr, "wait-status: condition not met in %.1f s\n", timeout);
    if (w.last) print_status(*w.last);
    return 1;
}

struct ModelWatch {
    std::optional<memtirl::learned_model_t> model;
    int64_t request_id = 0;
    int64_t model_id = 0;
    int min_demos = 0;
    void on(const lcm::ReceiveBuffer *, const std::string &, const memtirl::learned_model_t *m)
    {
        if (request_id && m->request_id != request_id) return;
        if (model_id && m->model_id != model_id) return;
        if (m->num_demos < min_demos) return;
        model = *m;
    }
    static void cb(const lcm::ReceiveBuffer *r, const std::string &c, const memtirl::learned_model_t *m, ModelWatch *w) { w->on(r, c, m); }
};

int cmd_wait_model(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    ModelWatch w;
    w.request_id = int64_t(a.num("request-id", 0));
    w.model_id = int64_t(a.num("model-id", 0));
    w.min_demos = int(a.num("min-demos", 0));
    memtirl::BusTypedSubscription<memtirl::learned_model_t, ModelWatch> model_sub(g_auth(), lcm, "LEARNED_MODEL", &ModelWatch::cb, &w);
    // Lets a script know the subscription is in place before it starts a publisher.
    if (a.has("ready-file")) {
        FILE *f = std::fopen(a.str("ready-file").c_str(), "w");
        if (f) std::fclose(f);
    }
    const double timeout = a.num("timeout", 30);
    const auto t0 = Clock::now();
    while (!w.model && since(t0) < timeout)
        if (!pump(lcm, 100)) return 2;
    if (!w.model) {
        std::fprintf(stderr, "wait-model: no model in %.1f s\n", timeout);
        return 1;
    }
    const auto &m = *w.model;
    std::printf("model_id=%lld request=%lld status=%d behaviours=%d demos=%d has_ile=%d ile=%.6g "
                "ile_pct=%.4g seconds=%.3f update=%d parent=%lld added=%d moved=%d dw=%.4g states=%d "
                "b_added=%d b_removed=%d error=\"%s\"\n",
                (long long)m.model_id, (long long)m.request_id, m.status, m.num_behaviours,
                m.num_demos, m.has_ile, m.ile, m.ile_pct, m.seconds, m.update, (long long)m.parent_model_id,
                m.demos_added, m.demos_moved, m.max_weight_change, m.policy_states_changed, m.behaviours_added,
                m.behaviours_removed, m.error.c_str());
    bool ok = true;
    if (a.has("behaviours") && m.num_behaviours != int(a.num("behaviours", 0))) ok = false;
    if (a.has("demos") && m.num_demos != int(a.num("demos", 0))) ok = false;
    if (a.has("ok") && m.status != memtirl::learned_model_t::STATUS_OK) ok = false;
    if (a.has("ile") && !m.has_ile) ok = false;
    // Internal consistency every model must have.
    int assigned = 0;
    double mix = 0;
    for (const auto &b : m.behaviours) {
        assigned += b.num_assigned;
        mix += b.mixture_weight;
        if (b.num_states != int(a.num("states", OM_NUM_STATES))) ok = false;
    }
    if (m.status == memtirl::learned_model_t::STATUS_OK &&
        (assigned != m.num_demos || std::fabs(mix - 1.0) > 1e-6 || m.num_behaviours < 1))
        ok = false;
    for (int32_t d : m.assignment)
        if (d < 0 || d >= m.num_behaviours) ok = false;
    if (!ok) std::fprintf(stderr, "wait-model: the model does not satisfy the check\n");
    return ok ? 0 : 1;
}

struct ModelLog {
    FILE *out = nullptr;
    static void cb(const lcm::ReceiveBuffer *, const std::string &, const memtirl::learned_model_t *m, ModelLog *w)
    {
        // id utime request status, then (tools/experiment/incremental_figure.sh)
        // demos behaviours has_ile ile_pct update parent added moved.
        std::fprintf(w->out, "%lld %lld %lld %d %d %d %d %.6g %d %lld %d %d\n", (long long)m->model_id,
                     (long long)m->utime, (long long)m->request_id, m->status, m->num_demos, m->num_behaviours,
                     m->has_ile, m->ile_pct, m->update, (long long)m->parent_model_id, m->demos_added,
                     m->demos_moved);
        std::fflush(w->out);
    }
};

int cmd_watch_models(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    ModelLog w;
    w.out = std::fopen(a.str("out").c_str(), "a");
    if (!w.out) return 2;
    lcm.subscribeFunction("LEARNED_MODEL", &ModelLog::cb, &w);
    if (a.has("ready-file")) {
        FILE *f = std::fopen(a.str("ready-file").c_str(), "w");
        if (f) std::fclose(f);
    }
    const double duration = a.num("duration", 60);
    const auto t0 = Clock::now();
    while (since(t0) < duration)
        if (!pump(lcm, 100)) return 2;
    std::fclose(w.out);
    return 0;
}

/** A model is named by (model_id, utime): a re-published model repeats both,
 *  a reused id shows up with another utime. */
int cmd_check_models(const Args &a)
{
    FILE *f = std::fopen(a.str("file").c_str(), "r");
    if (!f) return 2;
    std::map<long long, long long> first_utime;
    long long id, ut, req;
    int st;
    long lines = 0, reused = 0;
    while (std::fscanf(f, "%lld %lld %lld %d", &id, &ut, &req, &st) == 4) {
        for (int ch = std::fgetc(f); ch != EOF && ch != '\n'; ch = std::fgetc(f)) {
        } // the lineage columns
        ++lines;
        if (id == 0) continue; // an answer that is no model
        auto it = first_utime.find(id);
        if (it == first_utime.end()) first_utime[id] = ut;
        else if (it->second != ut) {
            ++reused;
            std::fprintf(stderr, "check-models: model_id %lld names two models (utime %lld and %lld)\n", id,
                         it->second, ut);
        }
    }
    std::fclose(f);
    std::printf("check-models: %ld messages, %zu distinct model ids, %ld reused\n", lines, first_utime.size(), reused);
    if (a.has("min-models") && long(first_utime.size()) < long(a.num("min-models", 0))) return 1;
    return reused == 0 ? 0 : 1;
}

int cmd_status_rate(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    StatusWatch w;
    w.keep = true;
    memtirl::BusSubscription<StatusWatch> status_sub(g_auth(), lcm, "LEARNER_STATUS", &StatusWatch::cb, &w);
    const double duration = a.num("duration", 5);
    const double max_gap = a.num("max-gap", 1.5);
    const bool learning = a.has("learning");
    while (since(w.t0) < duration)
        if (!pump(lcm, 50)) return 2;
    if (w.all.size() < 2) {
        std::fprintf(stderr, "status-rate: %zu status messages in %.1f s\n", w.all.size(), duration);
        return 1;
    }
    // With --learning, only the stretch while the daemon reports learning
    // counts, and it must last at least --min-learning seconds.
    size_t first = 0, last = w.all.size() - 1;
    if (learning) {
        while (first < w.all.size() && w.all[first].second.state != memtirl::learner_status_t::STATE_LEARNING) ++first;
        if (first == w.all.size()) {
            std::fprintf(stderr, "status-rate: the daemon never reported learning\n");
            return 1;
        }
        last = first;
        while (last + 1 < w.all.size() && w.all[last + 1].second.state == memtirl::learner_status_t::STATE_LEARNING) ++last;
    }
    double worst = learning ? 0.0 : w.all.front().first; // the wait before the first one counts too
    for (size_t i = first + 1; i <= last; ++i) worst = std::max(worst, w.all[i].first - w.all[i - 1].first);
    if (!learning || last + 1 == w.all.size()) worst = std::max(worst, duration - w.all[last].first);
    const double span = w.all[last].first - w.all[first].first;
    const size_t count = last - first + 1;
    std::printf("status-rate: %zu messages over %.2f s%s (%.2f Hz), largest gap %.3f s\n", count, span,
                learning ? " of learning" : "", span > 0 ? double(count - 1) / span : 0.0, worst);
    if (worst > max_gap) return 1;
    if (learning && span < a.num("min-learning", 3)) {
        std::fprintf(stderr, "status-rate: learning lasted only %.2f s of the window\n", span);
        return 1;
    }
    return 0;
}

int cmd_watch_status(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    StatusWatch w;
    memtirl::BusSubscription<StatusWatch> status_sub(g_auth(), lcm, "LEARNER_STATUS", &StatusWatch::cb, &w);
    const std::string out = a.str("out");
    const double duration = a.num("duration", 30);
    int64_t seq = -1;
    while (since(w.t0) < duration) {
        if (!pump(lcm, 100)) return 2;
        if (!w.last || w.last->seq == seq) continue;
        seq = w.last->seq;
        // Write-then-rename so a reader never sees a half line.
        std::string tmp = out + ".tmp";
        FILE *f = std::fopen(tmp.c_str(), "w");
        if (!f) return 2;
        std::fprintf(f, "%d %lld\n", w.last->demonstrations_held, (long long)w.last->demonstrations_accepted);
        std::fclose(f);
        std::rename(tmp.c_str(), out.c_str());
    }
    return 0;
}

/** Malformed messages, in kinds whose expected counter is known exactly. */
int cmd_garbage(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    Sampler smp;
    if (!lcm.good() || !smp.init(a)) return 2;
    const long valid = long(a.num("valid", 100));
    const long invalid = long(a.num("invalid", 1000));
    const int64_t first = int64_t(a.num("first-id", 1));
    const double rate = a.num("rate", 2000);
    std::map<std::string, long> expect;
    long dups = 0;
    const long total = valid + invalid;
    // Spread the valid ones evenly among the invalid ones.
    std::vector<char> is_valid(size_t(total), 0);
    for (long i = 0; i < valid; ++i) is_valid[size_t(i * total / valid)] = 1;
    long vi = 0, kind = 0;
    const auto t0 = Clock::now();
    for (long i = 0; i < total; ++i) {
        pace(t0, i, rate);
        if (is_valid[size_t(i)]) {
            auto m = smp.sample(first + vi, int(vi % long(smp.policies.size())));
            ++vi;
            memtirl::bus_publish(g_auth(), lcm, "DEMONSTRATION", m);
            continue;
        }
        auto m = smp.sample(first + valid + 1000000 + i, 0);
        std::vector<uint8_t> buf;
        auto enc = [&](const memtirl::demonstration_t &d) {
            buf.resize(size_t(d.getEncodedSize()));
            d.encode(buf.data(), 0, int(buf.size()));
        };
        const char *channel = "DEMONSTRATION";
        switch (kind++ % 14) {
        case 0: // random bytes shorter than the largest valid message
            buf.resize(1 + om_rng_below(&smp.rng, 2000));
            for (auto &b : buf) b = uint8_t(om_rng_next(&smp.rng));
            ++expect["decode"];
            break;
        case 1: enc(m); buf.resize(buf.size() / 2); ++expect["decode"]; break;
        case 2: enc(m); buf[3] ^= 0x5A; ++expect["decode"]; break;
        case 3: m.states[5] = OM_NUM_STATES + 7; enc(m); ++expect["range"]; break;
        case 4: m.mdp_num_states = 127; enc(m); ++expect["range"]; break;
        case 5: m.actions[2] = 9; enc(m); ++expect["range"]; break;
        case 6: { // an inadmissible action: the first inadmissible one at step 0
            int s = m.states[0];
            int bad = -1;
            for (int act = 0; act < OM_NUM_ACTIONS && bad < 0; ++act)
                if (!om_action_admissible(s, act)) bad = act;
            m.actions[0] = int8_t(bad);
            enc(m);
            ++expect["inadmissible"];
            break;
        }
        case 7: { // an impossible transition at step 0
            int s = m.states[0], act = m.actions[0];
            for (int t = 0; t < OM_NUM_STATES; ++t)
                if (om_transition_prob(s, act, t) == 0.0) {
                    m.states[1] = int16_t(t);
                    break;
                }
            enc(m);
            ++expect["inadmissible"];
            break;
        }
        case 8: m.states.pop_back(); m.num_states -= 1; enc(m); ++expect["length"]; break;
        case 9: m.num_actions = 0; m.actions.clear(); m.num_states = 1; m.states.resize(1); enc(m); ++expect["length"]; break;
        case 10: { // longer than MAX_STEPS
            const int steps = memtirl::demonstration_t::MAX_STEPS + 50;
            m.num_actions = steps;
            m.num_states = steps + 1;
            m.actions.assign(size_t(steps), 2);
            m.states.assign(size_t(steps) + 1, 0);
            enc(m);
            ++expect["size"];
            break;
        }
        case 11: { // a duplicate of a valid demonstration already sent (or to be sent)
            auto d = smp.sample(first + std::max<long>(0, vi - 1), 0);
            enc(d);
            ++dups;
            break;
        }
        case 12: { // a learn request for a method nobody knows
            memtirl::learn_request_t r;
            r.utime = wall_utime();
            r.seq = i;
            r.request_id = 900000 + i;
            r.method = "no-such-method";
            r.if_busy = 0;
            r.seed = 1;
            r.max_clusters = 0;
            r.max_iterations = 0;
            r.incremental = 0;
            r.incremental_every = 0;
            r.incremental_seconds = 0;
            buf.resize(size_t(r.getEncodedSize()));
            r.encode(buf.data(), 0, int(buf.size()));
            channel = "LEARN_REQUEST";
            ++expect["request"];
            break;
        }
        case 13: // random bytes on LEARN_REQUEST
            buf.resize(1 + om_rng_below(&smp.rng, 200));
            for (auto &b : buf) b = uint8_t(om_rng_next(&smp.rng));
            channel = "LEARN_REQUEST";
            ++expect["decode"];
            break;
        }
        memtirl::bus_publish_raw(g_auth(), lcm, channel, buf.data(), buf.size());
    }
    std::printf("sent %ld valid and %ld invalid messages in %.3f s; expected:", valid, invalid, since(t0));
    for (const auto &kv : expect) std::printf(" %s=%ld", kv.first.c_str(), kv.second);
    std::printf(" duplicates<=%ld\n", dups);

    // Now check the daemon's counters (they start at 0: the test gives it a fresh process).
    StatusWatch w;
    memtirl::BusSubscription<StatusWatch> status_sub(g_auth(), lcm, "LEARNER_STATUS", &StatusWatch::cb, &w);
    const double timeout = a.num("timeout", 10);
    const auto t1 = Clock::now();
    while (since(t1) < timeout) {
        if (!pump(lcm, 100)) return 2;
        if (!w.last) continue;
        const auto &s = *w.last;
        const int64_t sum = s.rejected_decode + s.rejected_range + s.rejected_inadmissible +
                            s.rejected_length + s.rejected_nonfinite + s.rejected_size + s.rejected_request;
        if (s.demonstrations_held == valid && sum == invalid - dups &&
            s.rejected_decode == expect["decode"] && s.rejected_range == expect["range"] &&
            s.rejected_inadmissible == expect["inadmissible"] && s.rejected_length == expect["length"] &&
            s.rejected_size == expect["size"] && s.rejected_request == expect["request"] &&
            s.rejected_nonfinite == 0 && s.duplicates_ignored <= dups) {
            print_status(s);
            std::printf("counters add up: %lld rejected + %lld duplicates + %d held = %ld sent\n",
                        (long long)sum, (long long)s.duplicates_ignored, s.demonstrations_held, total);
            // Duplicates of a demonstration the daemon never got are accepted as new: none here,
            // since each one repeats an id that was sent before it.
            return s.duplicates_ignored == dups ? 0 : 1;
        }
        w.last.reset();
    }
    std::fprintf(stderr, "garbage: the counters do not add up within %.1f s\n", timeout);
    if (w.last) print_status(*w.last);
    return 1;
}

/** --channel C --type T --hex H [--count N]: T's fingerprint, then the bytes of H. */
int cmd_send_raw(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    if (!lcm.good()) return 2;
    std::vector<uint8_t> buf;
    if (a.has("type")) {
        const memtirl_wire_type_t *t = memtirl_wire_type_by_name(a.str("type").c_str());
        if (!t) {
            std::fprintf(stderr, "send-raw: no type %s\n", a.str("type").c_str());
            return 2;
        }
        for (int i = 7; i >= 0; --i) buf.push_back(uint8_t(uint64_t(t->fingerprint) >> (8 * i)));
    }
    const std::string hex = a.str("hex");
    if (hex.size() % 2) return 2;
    for (size_t i = 0; i < hex.size(); i += 2) buf.push_back(uint8_t(std::stoul(hex.substr(i, 2), nullptr, 16)));
    const long count = long(a.num("count", 1));
    for (long i = 0; i < count; ++i)
        if (memtirl::bus_publish_raw(g_auth(), lcm, a.str("channel"), buf.data(), buf.size()) != 0) return 2;
    return 0;
}

int cmd_ingest(const Args &a)
{
    lcm::LCM lcm(url_of(a));
    Sampler smp;
    if (!lcm.good() || !smp.init(a)) return 2;
    StatusWatch w;
    memtirl::BusSubscription<StatusWatch> status_sub(g_auth(), lcm, "LEARNER_STATUS", &StatusWatch::cb, &w);
    const long n = long(a.num("n", 20000));
    const double rate = a.num("rate", 5000);
    const int64_t first = int64_t(a.num("first-id", 1));
    // Pre-encode so that the publisher's own cost is only the send.
    std::vector<std::vector<uint8_t>> msgs(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) {
        auto m = smp.sample(first + i, int(i % long(smp.policies.size())));
        msgs[size_t(i)].resize(size_t(m.getEncodedSize()));
        m.encode(msgs[size_t(i)].data(), 0, int(msgs[size_t(i)].size()));
    }
    // The daemon's held count before we start.
    const auto tw = Clock::now();
    while (!w.last && since(tw) < 5) pump(lcm, 100);
    if (!w.last) return 2;
    const long before = w.last->demonstrations_held;
    const auto t0 = Clock::now();
    for (long i = 0; i < n; ++i) {
        pace(t0, i, rate);
        memtirl::bus_publish_raw(g_auth(), lcm, "DEMONSTRATION", msgs[size_t(i)].data(), msgs[size_t(i)].size());
    }
    const double send_s = since(t0);
    double accepted_at = -1;
    long held = before;
    const auto t1 = Clock::now();
    while (since(t1) < a.num("timeout", 10)) {
        pump(lcm, 10);
        if (w.last) held = w.last->demonstrations_held;
        if (held - before >= n) {
            accepted_at = since(t0);
            break;
        }
    }
    const long got = held - before;
    std::printf("ingest: offered %.0f/s, sent %ld in %.3f s (%.0f/s); accepted %ld (%ld lost)",
                rate, n, send_s, double(n) / send_s, got, n - got);
    if (accepted_at > 0) std::printf(", all accepted after %.3f s: %.0f demonstrations/s\n", accepted_at, double(n) / accepted_at);
    else std::printf("\n");
    return got == n ? 0 : 1;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: learner_test_tool publish|publish-file|garbage|wait-status|wait-model|"
                             "status-rate|watch-status|ingest|send-raw|watch-models|check-models [--key value ...]\n");
        return 2;
    }
    const std::string cmd = argv[1];
    Args a = parse(argc - 2, argv + 2);
    if (cmd == "publish") return cmd_publish(a);
    if (cmd == "publish-file") return cmd_publish_file(a);
    if (cmd == "garbage") return cmd_garbage(a);
    if (cmd == "wait-status") return cmd_wait_status(a);
    if (cmd == "wait-model") return cmd_wait_model(a);
    if (cmd == "status-rate") return cmd_status_rate(a);
    if (cmd == "watch-status") return cmd_watch_status(a);
    if (cmd == "ingest") return cmd_ingest(a);
    if (cmd == "send-raw") return cmd_send_raw(a);
    if (cmd == "watch-models") return cmd_watch_models(a);
    if (cmd == "check-models") return cmd_check_models(a);
    std::fprintf(stderr, "learner_test_tool: unknown command %s\n", cmd.c_str());
    return 2;
}
