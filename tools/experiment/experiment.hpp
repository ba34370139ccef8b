// The ILE experiment: demonstrations per (N, seed), every method on the same
// demonstrations, metrics per run (private to memtirl-experiment).
#ifndef MEMTIRL_EXPERIMENT_HPP
#define MEMTIRL_EXPERIMENT_HPP

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "memtirl/learner/experts.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

namespace memtirl::experiment {

/** Each seed draws B fresh true rewards: k of the F weights non-zero, each
 *  uniform in [-1, 1] (Choi & Kim 2012). */
struct RandomExperts {
    int behaviours = 0; ///< 0 = off
    int nonzero = 0;
};

struct Config {
    std::vector<learner::Behaviour> experts;
    std::vector<learner::ExpertModel> expert_models; ///< per behaviour; empty = all hard
    /** When non-empty, seed s uses instances[(s - 1) % size] as its true rewards. */
    std::vector<std::vector<learner::Behaviour>> instances;
    RandomExperts random_experts;
    /** When non-empty, the demonstrations of every run: the first N of them
     *  (labels used only for scoring) instead of sampling. */
    std::vector<learner::Trajectory> given_demos;
    /** When non-empty, the sampled demonstrations of each (N, seed) are written
     *  there as demos_n<N>_seed<S>.json (memtirl-trajectories, with labels). */
    std::string save_demos_dir;
    std::vector<std::string> methods;
    std::vector<int> sizes;
    int seeds = 10;
    int steps = 50;
    int threads = 2;
    int max_clusters = 6;
    std::map<std::string, std::map<std::string, double>> params; ///< per method
    /** Run only the jobs whose index (order method, n, seed) is shard_index
     *  modulo shard_count; every job's seeds depend only on (method, n, seed). */
    int shard_index = 0;
    int shard_count = 1;
};

struct Run {
    int job = 0; ///< index in the order method, n, seed of the whole (unsharded) sweep
    std::string method;
    int n = 0;
    int seed = 0;
    bool ok = false;
    std::string error;
    double ile = 0, ile_pct = 0, ile_all = 0, ile_all_pct = 0, ile_start = 0;
    int ile_states = 0;
    double evd = 0;                                       ///< mean start-weighted value loss (= ile_start)
    double matched_ile = 0, matched_ile_pct = 0, matched_evd = 0;
    int clusters = 0;
    int behaviours = 0;                                   ///< true behaviours present in the demonstrations
    double ari = 0, nmi = 0, fscore = 0;
    double seconds = 0;
    double cpu_seconds = 0; ///< CPU time of the learning thread (the wall clock is shared under load)
    int iterations = 0;
    double objective = 0;
};

/** Seed of the demonstrations of (n, seed); the same for every method. */
uint64_t demo_seed(int n, int seed);

/** The true behaviours of a seed (cfg.experts, an instance, or drawn). */
std::vector<learner::Behaviour> truth_for_seed(const Config &cfg, int num_features, int seed);

/** Runs every (method, n, seed) of cfg's shard on cfg.threads threads;
 *  results come back in the order method, n, seed whatever the scheduling. progress(done, total,
 *  last) is called under a lock after each run. */
std::vector<Run> run_experiment(const learner::TabularMdp &mdp, const Config &cfg,
                                const std::function<void(int, int, const Run &)> &progress);

} // namespace memtirl::experiment
#endif
