// memtirl-bench-baselines: time EM-MLIRL and DPM-BIRL at their defaults on the
// onion MDP over the experiment's demonstration counts, and print the medians
// (seconds per run, DPM-BIRL milliseconds per sweep) with the ILE reached.
// Times are thread CPU time, because the build machine is shared and wall
// time mostly measures the other jobs; the wall total is printed as well.
// Timing is printed, never asserted.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <ctime>
#include <vector>

#include "memtirl/learner/baselines/dpm_birl.hpp"
#include "memtirl/learner/baselines/em_mlirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "test_support.hpp"

using namespace memtirl::learner;
using namespace memtirl::learner::baselines;

namespace {

void usage(FILE *out) {
    std::fprintf(out,
                 "usage: memtirl-bench-baselines [--seeds N] [--sizes N,N,...] [--start MODE]\n"
                 "  Runs EM-MLIRL and DPM-BIRL (library defaults) on N demonstrations of 50 steps,\n"
                 "  half from each published behaviour, for every size and seed 1..N, and prints\n"
                 "  per size the median CPU seconds per run of each method, DPM-BIRL's median CPU\n"
                 "  milliseconds per sweep, and the mean ILE (percent, reached states) and clusters.\n"
                 "  --seeds N     seeds per size (default 3)\n"
                 "  --sizes LIST  demonstration counts (default 2,4,8,16,32,64,128)\n"
                 "  --start MODE  start distribution: single, conveyor-empty-list (default),\n"
                 "                conveyor, uniform\n"
                 "exit: 0 done, 1 a method failed, 2 bad usage\n");
}

double cpu_now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Stats {
    std::vector<double> seconds, ile_pct, clusters, sweep_ms;
};

bool evaluate(const TabularMdp &mdp, const std::vector<Trajectory> &demos, const MultiTaskResult &r,
              Stats &st) {
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &b : r.behaviours) learned.push_back(b.theta);
    Expected<Ile> ile = mean_inverse_learning_error(mdp, baselines::testing::default_thetas(), baselines::testing::labels_of(demos),
                                                    learned, r.assignment);
    if (!ile) {
        std::fprintf(stderr, "ILE: %s\n", ile.error().c_str());
        return false;
    }
    st.ile_pct.push_back(ile->ile_pct);
    st.clusters.push_back(static_cast<double>(r.behaviours.size()));
    return true;
}

double mean(const std::vector<double> &v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
}

} // namespace

int main(int argc, char **argv) {
    int seeds = 3;
    std::vector<int> sizes = {2, 4, 8, 16, 32, 64, 128};
    int start = OM_START_CONVEYOR_EMPTY_LIST;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        }
        if (i + 1 >= argc) {
            usage(stderr);
            return 2;
        }
        const std::string v = argv[++i];
        if (a == "--seeds") {
            seeds = std::atoi(v.c_str());
        } else if (a == "--sizes") {
            sizes.clear();
            size_t p = 0;
            while (p < v.size()) {
                size_t q = v.find(',', p);
                if (q == std::string::npos) q = v.size();
                sizes.push_back(std::atoi(v.substr(p, q - p).c_str()));
                p = q + 1;
            }
        } else if (a == "--start") {
            start = om_start_mode_from_name(v.c_str());
        } else {
            usage(stderr);
            return 2;
        }
    }
    if (seeds < 1 || start < 0 || sizes.empty() ||
        std::any_of(sizes.begin(), sizes.end(), [](int n) { return n < 2 || n % 2; })) {
        std::fprintf(stderr, "bad arguments: seeds >= 1, even sizes >= 2, a known start mode\n");
        usage(stderr);
        return 2;
    }
    Expected<TabularMdp> mdp = onion_mdp(start);
    if (!mdp) {
        std::fprintf(stderr, "onion MDP: %s\n", mdp.error().c_str());
        return 1;
    }
    const DpmBirlOptions dpm_defaults;
    const EmMlirlOptions em_defaults;
    std::printf("start %s, %d seeds per size; EM-MLIRL K=%d restarts=%d em_iterations=%d mstep=%d; "
                "DPM-BIRL sweeps=%d burn_in=%d weight_steps=%d\n",
                om_start_mode_name(start), seeds, em_defaults.clusters, em_defaults.restarts,
                em_defaults.em_iterations, em_defaults.mstep_iterations, dpm_defaults.iterations,
                dpm_defaults.burn_in, dpm_defaults.weight_steps);
    std::printf("%5s | %10s %9s %8s | %10s %9s %9s %8s   (CPU time)\n", "N", "em s/run", "em ILE%", "em D",
                "dpm s/run", "ms/sweep", "dpm ILE%", "dpm D");
    double em_total = 0, dpm_total = 0;
    const auto wall0 = std::chrono::steady_clock::now();
    for (int n : sizes) {
        Stats em, dpm;
        for (int seed = 1; seed <= seeds; ++seed) {
            const std::vector<Trajectory> demos =
                baselines::testing::sample_demos(*mdp, n / 2, 50, 1000 + static_cast<uint64_t>(seed));
            EmMlirlOptions eo;
            eo.seed = static_cast<uint64_t>(seed);
            double t0 = cpu_now();
            Expected<MultiTaskResult> er = em_mlirl_learn(*mdp, demos, eo);
            double s = cpu_now() - t0;
            if (!er) {
                std::fprintf(stderr, "EM-MLIRL N=%d seed %d: %s\n", n, seed, er.error().c_str());
                return 1;
            }
            em.seconds.push_back(s);
            em_total += s;
            if (!evaluate(*mdp, demos, *er, em)) return 1;
            DpmBirlOptions d;
            d.seed = static_cast<uint64_t>(seed);
            d.max_clusters = 6;
            t0 = cpu_now();
            Expected<DpmBirlResult> dr = dpm_birl_sample(*mdp, demos, d);
            s = cpu_now() - t0;
            if (!dr) {
                std::fprintf(stderr, "DPM-BIRL N=%d seed %d: %s\n", n, seed, dr.error().c_str());
                return 1;
            }
            dpm.seconds.push_back(s);
            dpm.sweep_ms.push_back(1e3 * s / d.iterations);
            dpm_total += s;
            if (!evaluate(*mdp, demos, dr->result, dpm)) return 1;
        }
        std::printf("%5d | %10.3f %9.3f %8.2f | %10.3f %9.3f %9.3f %8.2f\n", n, median(em.seconds),
                    mean(em.ile_pct), mean(em.clusters), median(dpm.seconds), median(dpm.sweep_ms),
                    mean(dpm.ile_pct), mean(dpm.clusters));
        std::fflush(stdout);
    }
    std::printf("total CPU: EM-MLIRL %.1f s, DPM-BIRL %.1f s for %zu sizes x %d seeds (wall %.1f s)\n", em_total,
                dpm_total, sizes.size(), seeds,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
    return 0;
}
