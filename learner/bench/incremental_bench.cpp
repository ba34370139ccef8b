// memtirl_incremental_bench: the targets of incremental ME-MTIRL
// (docs/learner-daemon.md, "Incremental mode").
//
//   cost  [--sizes 64,128,...] [--seed S] [--reps R]
//         per N: a cold run on the first N-16 demonstrations of the two
//         published onion behaviours, then on all N the warm update from it
//         and a cold run; prints the CPU seconds of both (median of R), their
//         ratio, the objective gap and whether the clusters agree.
//   third [--seeds N] [--first-seed S] [--every K] [--max-own M] [--mix 0|1]
//         per seed: 64 demonstrations of the two behaviours and a cold model,
//         then the stream goes on with the third behaviour of
//         learner/tests/data/three_behaviours.ini (--mix 1: all three in turn;
//         0: only the third), a warm update every K; prints after how many of
//         the third's demonstrations a model first has a cluster for it
//         (>= 90 % of the third's demonstrations in it, >= 90 % of it theirs).
//   spread [--n N] [--seed S]
//         how precise the reported objective is: N demonstrations of the two
//         behaviours, cold runs with seeds 1-5, and the warm update from the
//         seed-1 model converged to gradient 1e-5 (default), 1e-8 and 1e-9.
// Options: --experts FILE (default the three-behaviour file of the tests),
// --removal 0|1 (MemtirlWarmStart::removal_moves, default 1), --splits N
// (MemtirlWarmStart::split_tries, default 1).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/sampling.hpp"
#include "memtirl/learner/solvers.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
}

using namespace memtirl::learner;

namespace {

double cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Bench {
    TabularMdp mdp;
    std::vector<Policy> policies;
};

bool setup(Bench &b, const std::string &experts)
{
    Expected<TabularMdp> m = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    Expected<std::vector<Behaviour>> bs = load_behaviours(experts);
    if (!m || !bs || bs->size() < 3) {
        std::fprintf(stderr, "incremental_bench: cannot build the MDP or read 3 behaviours from %s\n", experts.c_str());
        return false;
    }
    b.mdp = std::move(*m);
    for (const Behaviour &x : *bs)
        b.policies.push_back(optimal_policy(b.mdp, x.theta)->policy);
    return true;
}

// n demonstrations of the behaviours `which` (round robin, shuffled), labels
// and ids continuing @p demos.
void extend(const Bench &b, std::vector<Trajectory> &demos, const std::vector<int> &which, int n, uint64_t seed)
{
    std::vector<Policy> pick;
    for (int w : which)
        pick.push_back(b.policies[size_t(w)]);
    Expected<std::vector<Trajectory>> d = sample_demonstrations(b.mdp, pick, n, 50, seed);
    if (!d)
        std::exit(70);
    for (Trajectory &t : *d) {
        t.label = which[size_t(t.label)];
        t.id = int64_t(demos.size());
        demos.push_back(t);
    }
}

bool g_removal = true; // --removal: MemtirlWarmStart::removal_moves
int g_splits = 1;      // --splits: MemtirlWarmStart::split_tries

MemtirlWarmStart warm_from(const MultiTaskResult &r, size_t total)
{
    MemtirlWarmStart w;
    w.removal_moves = g_removal;
    w.split_tries = g_splits;
    w.theta.resize(r.behaviours[0].theta.size(), int(r.behaviours.size()));
    for (size_t d = 0; d < r.behaviours.size(); ++d)
        w.theta.col(int(d)) = r.behaviours[d].theta;
    w.assignment = r.assignment;
    w.assignment.resize(total, -1);
    return w;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

int cmd_cost(const Bench &b, const std::vector<int> &sizes, uint64_t seed, int reps)
{
    std::printf("%6s %10s %10s %7s %12s %5s %4s\n", "N", "warm_cpu_s", "cold_cpu_s", "ratio", "obj_gap_rel", "ari", "D");
    for (int n : sizes) {
        std::vector<Trajectory> demos;
        extend(b, demos, {0, 1}, n - 16, seed);
        Expected<MultiTaskResult> first = memtirl_learn(b.mdp, demos, MemtirlOptions{});
        extend(b, demos, {0, 1}, 16, seed + 1000);
        if (!first)
            return 70;
        std::vector<double> tw, tc;
        Expected<MultiTaskResult> warm = Status::invalid(""), cold = Status::invalid("");
        for (int r = 0; r < reps; ++r) {
            double t0 = cpu_seconds();
            warm = memtirl_learn_warm(b.mdp, demos, MemtirlOptions{}, warm_from(*first, demos.size()));
            double t1 = cpu_seconds();
            cold = memtirl_learn(b.mdp, demos, MemtirlOptions{});
            double t2 = cpu_seconds();
            tw.push_back(t1 - t0);
            tc.push_back(t2 - t1);
        }
        if (!warm || !cold)
            return 70;
        const double gap = (cold->objective - warm->objective) / std::fabs(cold->objective);
        std::printf("%6d %10.3f %10.3f %7.3f %12.3e %5.2f %4zu\n", n, median(tw), median(tc), median(tw) / median(tc),
                    gap, *adjusted_rand_index(warm->assignment, cold->assignment), warm->behaviours.size());
        std::fflush(stdout);
    }
    return 0;
}

// Is there a cluster that is the third behaviour's?
bool third_found(const std::vector<Trajectory> &demos, const std::vector<int> &assignment, int third)
{
    int own = 0;
    for (const Trajectory &t : demos)
        own += t.label == third;
    if (own == 0)
        return false;
    for (int c = 0; c <= *std::max_element(assignment.begin(), assignment.end()); ++c) {
        int in = 0, mine = 0;
        for (size_t i = 0; i < demos.size(); ++i)
            if (assignment[i] == c) {
                ++in;
                mine += demos[i].label == third;
            }
        if (in > 0 && mine >= 0.9 * own && mine >= 0.9 * in)
            return true;
    }
    return false;
}

int cmd_third(const Bench &b, int seeds, uint64_t first_seed, int every, int max_own, bool mix)
{
    std::printf("%6s %10s %8s %10s\n", "seed", "found_at", "updates", "cpu_s");
    int ok = 0;
    for (int k = 0; k < seeds; ++k) {
        const uint64_t seed = first_seed + uint64_t(k);
        std::vector<Trajectory> demos;
        extend(b, demos, {0, 1}, 64, seed * 7919);
        Expected<MultiTaskResult> model = memtirl_learn(b.mdp, demos, MemtirlOptions{});
        if (!model)
            return 70;
        int own = 0, updates = 0, found_at = -1;
        const double t0 = cpu_seconds();
        for (int batch = 0; own < max_own && found_at < 0; ++batch) {
            const size_t before = demos.size();
            extend(b, demos, mix ? std::vector<int>{0, 1, 2} : std::vector<int>{2}, every,
                   seed * 7919 + 1 + uint64_t(batch));
            for (size_t i = before; i < demos.size(); ++i)
                own += demos[i].label == 2;
            Expected<MultiTaskResult> next =
                memtirl_learn_warm(b.mdp, demos, MemtirlOptions{}, warm_from(*model, demos.size()));
            if (!next)
                return 70;
            model = std::move(next);
            ++updates;
            if (third_found(demos, model->assignment, 2))
                found_at = own;
        }
        ok += found_at >= 0 && found_at <= 32;
        std::printf("%6llu %10d %8d %10.3f\n", (unsigned long long)seed, found_at, updates, cpu_seconds() - t0);
        std::fflush(stdout);
    }
    std::printf("found within 32 of its own demonstrations: %d of %d seeds\n", ok, seeds);
    return 0;
}

int cmd_spread(const Bench &b, int n, uint64_t seed)
{
    std::vector<Trajectory> demos;
    extend(b, demos, {0, 1}, n, seed);
    Expected<MultiTaskResult> base = Status::invalid("");
    for (uint64_t s = 1; s <= 5; ++s) {
        MemtirlOptions o;
        o.seed = s;
        Expected<MultiTaskResult> c = memtirl_learn(b.mdp, demos, o);
        if (!c)
            return 70;
        std::printf("cold seed %llu: objective %.10f, %zu behaviours\n", (unsigned long long)s, c->objective,
                    c->behaviours.size());
        if (s == 1)
            base = std::move(c);
    }
    for (double tol : {1e-5, 1e-8, 1e-9}) {
        MemtirlOptions o;
        o.gradient_tolerance = tol;
        if (tol < 1e-5) {
            o.theta_iterations = 300;
            o.max_outer_iterations = 40;
        }
        Expected<MultiTaskResult> w = memtirl_learn_warm(b.mdp, demos, o, warm_from(*base, demos.size()));
        if (!w)
            return 70;
        std::printf("warm from seed 1, gradient tolerance %g: objective %.10f\n", tol, w->objective);
    }
    return 0;
}

std::vector<int> parse_list(const char *s)
{
    std::vector<int> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        out.push_back(std::atoi(item.c_str()));
    return out;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2 || (std::strcmp(argv[1], "cost") && std::strcmp(argv[1], "third") && std::strcmp(argv[1], "spread"))) {
        std::fprintf(stderr, "usage: memtirl_incremental_bench cost|third|spread [options] (see the source's header)\n");
        return 64;
    }
    std::string experts = std::string(MEMTIRL_SOURCE_DIR) + "/learner/tests/data/three_behaviours.ini";
    std::vector<int> sizes = {64, 128, 256, 512, 1024};
    uint64_t seed = 1;
    int reps = 3, seeds = 10, every = 16, max_own = 64, mix = 1, n = 64;
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string o = argv[i];
        const char *v = argv[i + 1];
        if (o == "--sizes") sizes = parse_list(v);
        else if (o == "--seed" || o == "--first-seed") seed = std::strtoull(v, nullptr, 10);
        else if (o == "--reps") reps = std::max(1, std::atoi(v));
        else if (o == "--seeds") seeds = std::max(1, std::atoi(v));
        else if (o == "--every") every = std::max(1, std::atoi(v));
        else if (o == "--max-own") max_own = std::max(1, std::atoi(v));
        else if (o == "--mix") mix = std::atoi(v);
        else if (o == "--experts") experts = v;
        else if (o == "--n") n = std::max(4, std::atoi(v));
        else if (o == "--removal") g_removal = std::atoi(v) != 0;
        else if (o == "--splits") g_splits = std::max(0, std::atoi(v));
        else {
            std::fprintf(stderr, "incremental_bench: unknown option %s\n", o.c_str());
            return 64;
        }
    }
    Bench b;
    if (!setup(b, experts))
        return 66;
    if (std::strcmp(argv[1], "spread") == 0)
        return cmd_spread(b, n, seed);
    return std::strcmp(argv[1], "cost") == 0 ? cmd_cost(b, sizes, seed, reps)
                                             : cmd_third(b, seeds, seed, every, max_own, mix != 0);
}
