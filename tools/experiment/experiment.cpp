// Runs of the ILE experiment; each run is independent and deterministic, so
// a pool of threads can take them in any order.
#include "experiment.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include <time.h>

#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/solvers.hpp"

extern "C" {
#include "memtirl/trajectory.h"
}

namespace memtirl::experiment {

using namespace memtirl::learner;

uint64_t demo_seed(int n, int seed)
{
    return 0x6d656d7469726cull ^ (static_cast<uint64_t>(n) << 32) ^ static_cast<uint64_t>(seed);
}

std::vector<Behaviour> truth_for_seed(const Config &cfg, int num_features, int seed)
{
    if (!cfg.instances.empty())
        return cfg.instances[static_cast<size_t>(seed - 1) % cfg.instances.size()];
    if (cfg.random_experts.behaviours <= 0)
        return cfg.experts;
    // Its own stream, so the demonstrations' seeds stay those of fixed experts.
    om_rng_t rng;
    om_rng_seed(&rng, 0x696e7374616e6365ull ^ static_cast<uint64_t>(seed));
    const int k = std::min(cfg.random_experts.nonzero, num_features);
    std::vector<Behaviour> out(cfg.random_experts.behaviours);
    std::vector<int> idx(num_features);
    for (size_t b = 0; b < out.size(); ++b) {
        out[b].name = "random-" + std::to_string(b);
        out[b].theta = Eigen::VectorXd::Zero(num_features);
        for (int f = 0; f < num_features; ++f)
            idx[f] = f;
        for (int q = 0; q < k; ++q) { // partial Fisher-Yates: k distinct features
            int j = q + static_cast<int>(om_rng_below(&rng, static_cast<uint32_t>(num_features - q)));
            std::swap(idx[q], idx[j]);
            out[b].theta(idx[q]) = 2.0 * om_rng_uniform(&rng) - 1.0;
        }
    }
    return out;
}

namespace {

// Each run learns on one pool thread, so this thread's CPU time is the run's
// cost whatever else the machine is doing (the BLAS is the single-threaded
// reference one).
double thread_cpu_seconds() {
    timespec ts{};
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct SeedTruth {
    std::vector<Eigen::VectorXd> theta;
    std::vector<ExpertPolicy> experts;
    std::string error;
};

SeedTruth make_truth(const TabularMdp &mdp, const Config &cfg, int seed)
{
    SeedTruth t;
    std::vector<Behaviour> bs = truth_for_seed(cfg, mdp.num_features, seed);
    for (size_t b = 0; b < bs.size(); ++b) {
        ExpertModel model = b < cfg.expert_models.size() ? cfg.expert_models[b] : ExpertModel{};
        Expected<ExpertPolicy> p = make_expert_policy(mdp, bs[b].theta, model);
        if (!p) {
            t.error = "expert " + bs[b].name + ": " + p.error();
            return t;
        }
        t.theta.push_back(bs[b].theta);
        t.experts.push_back(std::move(*p));
    }
    return t;
}

Run one_run(const TabularMdp &mdp, const Config &cfg, const SeedTruth &truth_set, const std::string &method,
            int n, int seed)
{
    Run r;
    r.method = method;
    r.n = n;
    r.seed = seed;
    if (!truth_set.error.empty()) {
        r.error = truth_set.error;
        return r;
    }
    const std::vector<Eigen::VectorXd> &truth = truth_set.theta;
    Expected<std::vector<Trajectory>> demos = Status::invalid("no demonstrations");
    if (!cfg.given_demos.empty()) {
        if (n > static_cast<int>(cfg.given_demos.size())) {
            r.error = "N = " + std::to_string(n) + " but the demonstrations file holds " +
                      std::to_string(cfg.given_demos.size());
            return r;
        }
        demos = std::vector<Trajectory>(cfg.given_demos.begin(), cfg.given_demos.begin() + n);
    } else {
        demos = sample_expert_demonstrations(mdp, truth_set.experts, n, cfg.steps, demo_seed(n, seed));
    }
    if (!demos) {
        r.error = demos.error();
        return r;
    }
    // Every method sees the same set, so the first method's run writes it.
    if (!cfg.save_demos_dir.empty() && cfg.given_demos.empty() && method == cfg.methods.front()) {
        Status st = save_trajectories(cfg.save_demos_dir + "/demos_n" + std::to_string(n) + "_seed" +
                                          std::to_string(seed) + ".json",
                                      *demos);
        if (!st) {
            r.error = st.message();
            return r;
        }
    }
    std::unique_ptr<Method> m = make_method(method);
    if (!m) {
        r.error = "unknown method " + method;
        return r;
    }
    MethodOptions mo;
    mo.seed = static_cast<uint64_t>(seed);
    mo.max_clusters = cfg.max_clusters;
    auto it = cfg.params.find(method);
    if (it != cfg.params.end())
        mo.params = it->second;
    // Learners never see labels: hand them unlabeled copies.
    std::vector<Trajectory> unlabeled = *demos;
    std::vector<int> labels;
    for (Trajectory &t : unlabeled) {
        labels.push_back(t.label);
        t.label = -1;
    }
    auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = thread_cpu_seconds();
    Expected<MultiTaskResult> res = m->learn(mdp, unlabeled, mo, {});
    r.cpu_seconds = thread_cpu_seconds() - cpu0;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!res) {
        r.error = res.error();
        return r;
    }
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &b : res->behaviours)
        learned.push_back(b.theta);
    Expected<Ile> ile = mean_inverse_learning_error(mdp, truth, labels, learned, res->assignment);
    Expected<MatchedIle> matched = matched_inverse_learning_error(mdp, truth, labels, learned, res->assignment);
    Expected<double> ari = adjusted_rand_index(labels, res->assignment);
    Expected<double> nmi = normalized_mutual_information(labels, res->assignment);
    Expected<double> fs = pairwise_f_score(labels, res->assignment);
    if (!ile || !matched || !ari || !nmi || !fs) {
        r.error = !ile ? ile.error() : !matched ? matched.error() : !ari ? ari.error() : !nmi ? nmi.error() : fs.error();
        return r;
    }
    r.ok = true;
    r.ile = ile->ile;
    r.ile_pct = ile->ile_pct;
    r.ile_all = ile->ile_all;
    r.ile_all_pct = ile->ile_all_pct;
    r.ile_start = ile->ile_start;
    r.ile_states = ile->num_states;
    r.evd = ile->ile_start;
    r.matched_ile = matched->mean.ile;
    r.matched_ile_pct = matched->mean.ile_pct;
    r.matched_evd = matched->mean.ile_start;
    r.clusters = count_clusters(res->assignment);
    r.behaviours = count_clusters(labels);
    r.ari = *ari;
    r.nmi = *nmi;
    r.fscore = *fs;
    r.iterations = res->iterations;
    r.objective = res->objective;
    return r;
}

} // namespace

std::vector<Run> run_experiment(const TabularMdp &mdp, const Config &cfg,
                                const std::function<void(int, int, const Run &)> &progress)
{
    std::vector<Run> out;
    // True rewards and expert policies per seed, solved once and shared by
    // every method and size; fixed experts are solved once for all seeds.
    const bool per_seed = !cfg.instances.empty() || cfg.random_experts.behaviours > 0;
    std::vector<SeedTruth> truths(per_seed ? cfg.seeds : 1);
    std::vector<char> truth_ready(truths.size(), 0);
    std::mutex truth_mu;
    auto truth_of = [&](int seed) -> const SeedTruth & {
        size_t k = per_seed ? static_cast<size_t>(seed - 1) : 0;
        {
            std::lock_guard<std::mutex> lock(truth_mu);
            if (truth_ready[k])
                return truths[k];
        }
        SeedTruth t = make_truth(mdp, cfg, seed);
        std::lock_guard<std::mutex> lock(truth_mu);
        if (!truth_ready[k]) {
            truths[k] = std::move(t);
            truth_ready[k] = 1;
        }
        return truths[k];
    };
    struct Job {
        std::string method;
        int n, seed;
    };
    std::vector<Job> jobs;
    std::vector<int> job_index;
    int index = 0;
    for (const std::string &m : cfg.methods)
        for (int n : cfg.sizes)
            for (int s = 1; s <= cfg.seeds; ++s, ++index)
                if (index % cfg.shard_count == cfg.shard_index) {
                    jobs.push_back({m, n, s});
                    job_index.push_back(index);
                }
    out.resize(jobs.size());
    // Biggest runs first so the pool ends together.
    std::vector<size_t> order(jobs.size());
    for (size_t i = 0; i < order.size(); ++i)
        order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return jobs[a].n > jobs[b].n; });
    std::atomic<size_t> next{0};
    std::mutex mu;
    int done = 0;
    auto worker = [&]() {
        for (;;) {
            size_t k = next.fetch_add(1);
            if (k >= order.size())
                return;
            const Job &j = jobs[order[k]];
            Run r = one_run(mdp, cfg, truth_of(j.seed), j.method, j.n, j.seed);
            r.job = job_index[order[k]];
            std::lock_guard<std::mutex> lock(mu);
            out[order[k]] = r;
            ++done;
            if (progress)
                progress(done, static_cast<int>(jobs.size()), r);
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < cfg.threads; ++t)
        pool.emplace_back(worker);
    worker();
    for (std::thread &t : pool)
        t.join();
    return out;
}

} // namespace memtirl::experiment
