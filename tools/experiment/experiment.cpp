// Runs of the ILE experiment; each run is independent and deterministic, so
// a pool of threads can take them in any order.
#include "experiment.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/sampling.hpp"
#include "memtirl/learner/solvers.hpp"

namespace memtirl::experiment {

using namespace memtirl::learner;

uint64_t demo_seed(int n, int seed)
{
    return 0x6d656d7469726cull ^ (static_cast<uint64_t>(n) << 32) ^ static_cast<uint64_t>(seed);
}

namespace {

Run one_run(const TabularMdp &mdp, const Config &cfg, const std::vector<Policy> &policies,
            const std::vector<Eigen::VectorXd> &truth, const std::string &method, int n, int seed)
{
    Run r;
    r.method = method;
    r.n = n;
    r.seed = seed;
    Expected<std::vector<Trajectory>> demos = sample_demonstrations(mdp, policies, n, cfg.steps, demo_seed(n, seed));
    if (!demos) {
        r.error = demos.error();
        return r;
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
    Expected<MultiTaskResult> res = m->learn(mdp, unlabeled, mo, {});
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!res) {
        r.error = res.error();
        return r;
    }
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &b : res->behaviours)
        learned.push_back(b.theta);
    Expected<Ile> ile = mean_inverse_learning_error(mdp, truth, labels, learned, res->assignment);
    Expected<double> ari = adjusted_rand_index(labels, res->assignment);
    if (!ile || !ari) {
        r.error = !ile ? ile.error() : ari.error();
        return r;
    }
    r.ok = true;
    r.ile = ile->ile;
    r.ile_pct = ile->ile_pct;
    r.ile_all = ile->ile_all;
    r.ile_all_pct = ile->ile_all_pct;
    r.ile_start = ile->ile_start;
    r.ile_states = ile->num_states;
    r.clusters = count_clusters(res->assignment);
    r.ari = *ari;
    r.iterations = res->iterations;
    r.objective = res->objective;
    return r;
}

} // namespace

std::vector<Run> run_experiment(const TabularMdp &mdp, const Config &cfg,
                                const std::function<void(int, int, const Run &)> &progress)
{
    std::vector<Policy> policies;
    std::vector<Eigen::VectorXd> truth;
    std::vector<Run> out;
    for (const Behaviour &b : cfg.experts) {
        Expected<ValueFunction> vf = optimal_policy(mdp, b.theta);
        if (!vf) {
            Run r;
            r.error = "expert " + b.name + ": " + vf.error();
            out.push_back(r);
            return out;
        }
        policies.push_back(vf->policy);
        truth.push_back(b.theta);
    }
    struct Job {
        std::string method;
        int n, seed;
    };
    std::vector<Job> jobs;
    for (const std::string &m : cfg.methods)
        for (int n : cfg.sizes)
            for (int s = 1; s <= cfg.seeds; ++s)
                jobs.push_back({m, n, s});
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
            Run r = one_run(mdp, cfg, policies, truth, j.method, j.n, j.seed);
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
