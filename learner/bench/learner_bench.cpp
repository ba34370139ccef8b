// memtirl_learner_bench: prints medians of
//  1. ME-MTIRL on 64 demonstrations x 50 steps of the two default behaviours
//     (one thread), wall and CPU time;
//  2. one trajectory-level soft backward pass plus forward pass (50 steps) on a
//     synthetic sparse MDP (default 10^6 states, 8 actions, 3 successors),
//     as effective memory bandwidth, against a streaming copy measured in the
//     same run;
//  3. the causal soft-VI backward + gradient pass on the onion MDP.
// Timing is reported, never asserted.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/sampling.hpp"
#include "memtirl/learner/solvers.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
#include "memtirl/proc.h"
#include "memtirl/trajectory.h"
}

using namespace memtirl::learner;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Successors are drawn within +-window states of s (banded, like chain and
// grid MDPs), or anywhere when window <= 0 (no locality at all).
TabularMdp synthetic(int S, int A, int succ, int K, int window, uint64_t seed)
{
    om_rng_t rng;
    om_rng_seed(&rng, seed);
    TabularMdp m;
    m.num_states = S;
    m.num_actions = A;
    m.num_features = K;
    m.discount = 0.99;
    m.horizon = 50;
    const long R = (long)S * A, nnz = R * succ;
    m.state_row_begin.resize(S + 1);
    m.row_state.resize(R);
    m.row_action.resize(R);
    for (int s = 0; s <= S; ++s)
        m.state_row_begin[s] = s * A;
    for (long r = 0; r < R; ++r) {
        m.row_state[r] = (int)(r / A);
        m.row_action[r] = (int)(r % A);
    }
    m.P.resize(R, S);
    m.P.resizeNonZeros(nnz);
    m.phi.resize(nnz, K);
    m.expected_phi.setZero(R, K);
    int *outer = m.P.outerIndexPtr(), *inner = m.P.innerIndexPtr();
    double *val = m.P.valuePtr();
    for (long r = 0; r < R; ++r) {
        outer[r] = (int)(r * succ);
        int cols[8];
        for (int q = 0; q < succ; ++q) {
            bool dup;
            do {
                if (window > 0) {
                    long c = (long)(r / A) + (long)om_rng_below(&rng, 2 * window + 1) - window;
                    cols[q] = (int)(((c % S) + S) % S);
                } else {
                    cols[q] = (int)om_rng_below(&rng, S);
                }
                dup = false;
                for (int p = 0; p < q; ++p)
                    dup |= cols[p] == cols[q];
            } while (dup);
        }
        std::sort(cols, cols + succ);
        double w[8], tot = 0;
        for (int q = 0; q < succ; ++q)
            tot += (w[q] = 0.1 + om_rng_uniform(&rng));
        for (int q = 0; q < succ; ++q) {
            long j = r * succ + q;
            inner[j] = cols[q];
            val[j] = w[q] / tot;
            for (int k = 0; k < K; ++k)
                m.phi(j, k) = (om_rng_next(&rng) >> 62) == 0 ? 1.0 : 0.0;
        }
    }
    outer[R] = (int)nnz;
    for (long r = 0; r < R; ++r)
        for (long j = outer[r]; j < outer[r + 1]; ++j)
            m.expected_phi.row(r) += val[j] * m.phi.row(j);
    m.start = Eigen::VectorXd::Constant(S, 1.0 / S);
    return m;
}

void bench_memtirl(int reps)
{
    Expected<TabularMdp> mdp = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    Expected<std::vector<Behaviour>> bs = load_behaviours("");
    std::vector<Policy> pols;
    for (const Behaviour &b : *bs)
        pols.push_back(optimal_policy(*mdp, b.theta)->policy);
    std::vector<double> wall, cpu;
    int right = 0;
    for (int rep = 0; rep < reps; ++rep) {
        Expected<std::vector<Trajectory>> demos = sample_demonstrations(*mdp, pols, 64, 50, 1000 + rep);
        MemtirlOptions o;
        o.seed = rep + 1;
        double c0 = cpu_seconds();
        auto t0 = Clock::now();
        Expected<MultiTaskResult> r = memtirl_learn(*mdp, *demos, o);
        wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
        cpu.push_back(cpu_seconds() - c0);
        if (r && r->behaviours.size() == 2)
            ++right;
    }
    std::printf("memtirl 64 demos x 50 steps (1 thread): median wall %.3f s, median CPU %.3f s "
                "(min %.3f, max %.3f; %d runs, %d found 2 behaviours)\n",
                median(wall), median(cpu), *std::min_element(cpu.begin(), cpu.end()),
                *std::max_element(cpu.begin(), cpu.end()), reps, right);
}

void bench_causal_pass(int reps)
{
    Expected<TabularMdp> mdp = onion_mdp(OM_START_CONVEYOR_EMPTY_LIST);
    Expected<std::vector<Behaviour>> bs = load_behaviours("");
    std::vector<Policy> pols;
    for (const Behaviour &b : *bs)
        pols.push_back(optimal_policy(*mdp, b.theta)->policy);
    Expected<std::vector<Trajectory>> demos = sample_demonstrations(*mdp, pols, 64, 50, 7);
    CausalMaxEnt c(*mdp);
    c.prepare(*demos);
    Eigen::VectorXd th = (*bs)[0].theta, w = Eigen::VectorXd::Ones(64);
    std::vector<double> t;
    double sink = 0;
    for (int rep = 0; rep < reps; ++rep) {
        double t0 = cpu_seconds();
        for (int k = 0; k < 100; ++k) {
            th(0) += 1e-9;
            c.backward(th);
            sink += c.log_likelihoods()(0) + c.gradient(w)(0);
        }
        t.push_back((cpu_seconds() - t0) / 100);
    }
    std::printf("causal MaxEnt evaluation on the onion MDP (backward + log-lik + gradient, 50 steps, 64 demos): "
                "median %.1f us CPU%s\n", 1e6 * median(t), sink == 12345 ? " " : "");
}

void bench_bandwidth(int S, int reps, int window)
{
    const int A = 8, succ = 3, K = 4, T = 50;
    std::printf("synthetic MDP: %d states, %d actions, %d successors %s, %d features\n", S, A, succ,
                window > 0 ? ("within +-" + std::to_string(window) + " states").c_str() : "anywhere", K);
    std::fflush(stdout);
    TabularMdp m = synthetic(S, A, succ, K, window, 99);
    const double nnz = (double)m.num_nonzeros(), rows = m.num_rows();
    Eigen::VectorXd theta = Eigen::VectorXd::LinSpaced(K, -0.5, 0.5);
    TrajectoryMaxEnt eng(m);
    // Warm up (allocations, page faults) outside the timing.
    eng.backward(theta, T);
    Eigen::VectorXd f = eng.expected_features(m.start, T);
    // CPU time of this thread: on a shared machine wall time mostly measures
    // the other processes; both are printed.
    std::vector<double> tb, tf, wb;
    for (int rep = 0; rep < reps; ++rep) {
        auto w0 = Clock::now();
        double t0 = cpu_seconds();
        eng.backward(theta, T);
        double t1 = cpu_seconds();
        f = eng.expected_features(m.start, T);
        double t2 = cpu_seconds();
        tb.push_back(t1 - t0);
        tf.push_back(t2 - t1);
        wb.push_back(std::chrono::duration<double>(Clock::now() - w0).count());
    }
    // Compulsory traffic per step (gathers and scatters counted as one 8-byte access):
    // backward: weight 8 + column 4 + gathered W 8 per nonzero, row pointer 4 per row,
    //           write + rescale 24 per state;
    // forward:  column 4 + weight 8 + gathered W 8 + occupancy read/write 16 + scattered
    //           d read/write 16 per nonzero, row pointer 4 per row, d, W_k, clear 24 per state.
    // Setup outside the step loop (exp of theta.phi, features of the occupancy) is timed but not counted.
    double bytes_b = T * (20.0 * nnz + 4.0 * rows + 24.0 * S);
    double bytes_f = T * (52.0 * nnz + 4.0 * rows + 24.0 * S);
    double bw = (bytes_b + bytes_f) / (median(tb) + median(tf)) / 1e9;
    // Streaming copy of a buffer as large as the MDP's nonzero values.
    size_t n = (size_t)nnz;
    std::vector<double> src(n, 1.0), dst(n, 0.0);
    std::vector<double> tc;
    std::memcpy(dst.data(), src.data(), n * sizeof(double)); // page in
    for (int rep = 0; rep < std::max(5, reps); ++rep) {
        double t0 = cpu_seconds();
        std::memcpy(dst.data(), src.data(), n * sizeof(double));
        tc.push_back(cpu_seconds() - t0);
        src[rep % n] += dst[(rep * 7) % n];
    }
    double copy_bw = 2.0 * n * sizeof(double) / median(tc) / 1e9;
    std::printf("trajectory soft VI, %d steps, %.0f nonzeros: backward median %.3f s, forward median %.3f s CPU "
                "(%d runs; median wall of both %.3f s); effective bandwidth %.2f GB/s\n",
                T, nnz, median(tb), median(tf), reps, median(wb), bw);
    std::printf("streaming copy (memcpy, %.0f MB): %.2f GB/s (read + write)\n", n * 8.0 / 1e6, copy_bw);
    std::printf("ratio soft VI / copy: %.2f (target >= 0.33); check sum %.6g\n", bw / copy_bw, f.sum());
    std::fflush(stdout);
}

// The pass the issue-18 comparison with imitation's mce_partition_fh +
// mce_occupancy_measures times: finite-horizon soft VI (50 steps) and the
// forward occupancy from the start distribution, on random MDPs of 8 actions,
// 3 successors anywhere, 8 features. Median CPU time of reps x batch passes.
void bench_soft_pass(const std::vector<int> &sizes, int reps)
{
    for (int S : sizes) {
        TabularMdp m = synthetic(S, 8, 3, 8, 0, 17);
        Eigen::VectorXd theta = Eigen::VectorXd::LinSpaced(8, -0.5, 0.5);
        const int batch = std::max(1, 200000 / S);
        std::vector<double> t;
        double sink = 0.0;
        for (int rep = 0; rep < reps; ++rep) {
            double t0 = cpu_seconds();
            for (int b = 0; b < batch; ++b) {
                Expected<SoftValueResult> sv = soft_value_iteration(m, theta, 50, 1.0);
                Expected<Visitation> vis = forward_visitation(m, sv->log_policy, m.start, 50);
                sink += vis->features(0);
            }
            t.push_back((cpu_seconds() - t0) / batch);
        }
        std::printf("soft VI + occupancy, %d states x 8 actions x 3 successors anywhere, 50 steps: "
                    "median %.3f ms CPU per pass (%d x %d passes)%s\n",
                    S, 1e3 * median(t), reps, batch, sink == 12345 ? " " : "");
        std::fflush(stdout);
    }
}

} // namespace

int main(int argc, char **argv)
{
    int states = 1000000, reps = 5, window = 1024;
    bool large = true, only_soft = false;
    std::vector<int> soft_sizes;
    const char *prog = "memtirl_learner_bench";
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--states" && i + 1 < argc) {
            if (mt_opt_int(prog, "--states", argv[++i], 10, 100000000, &states) != 0) return MT_EXIT_USAGE;
        } else if (a == "--repeats" && i + 1 < argc) {
            if (mt_opt_int(prog, "--repeats", argv[++i], 1, 1000, &reps) != 0) return MT_EXIT_USAGE;
        } else if (a == "--window" && i + 1 < argc) {
            if (mt_opt_int(prog, "--window", argv[++i], 0, 100000000, &window) != 0) return MT_EXIT_USAGE;
        } else if (a == "--no-large")
            large = false;
        else if (a == "--soft-sizes" && i + 1 < argc) {
            // Comma-separated state counts for bench_soft_pass.
            std::string list = argv[++i];
            size_t pos = 0;
            while (pos <= list.size()) {
                size_t end = list.find(',', pos);
                std::string item = list.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
                int v;
                if (mt_opt_int(prog, "--soft-sizes", item.c_str(), 10, 10000000, &v) != 0)
                    return MT_EXIT_USAGE;
                soft_sizes.push_back(v);
                if (end == std::string::npos)
                    break;
                pos = end + 1;
            }
        } else if (a == "--only-soft")
            only_soft = true;
        else {
            std::fprintf(stderr,
                         "usage: memtirl_learner_bench [--states S] [--repeats R] [--window W] [--no-large]\n"
                         "                             [--soft-sizes S1,S2,...] [--only-soft]\n"
                         "prints medians of ME-MTIRL (64 demos), the causal pass, and the soft-VI\n"
                         "bandwidth on a synthetic MDP of S states (default 1000000; successors within\n"
                         "+-W states, default 1024, 0 = anywhere) vs memcpy; with --soft-sizes also\n"
                         "soft VI + forward occupancy (50 steps) on random MDPs of those sizes;\n"
                         "--only-soft runs only that\n"
                         "exit codes: 0 ok, 64 bad option. " MT_EXIT_SEE_README "\n");
            return MT_EXIT_USAGE;
        }
    }
    bench_soft_pass(soft_sizes, reps);
    if (only_soft)
        return 0;
    bench_memtirl(reps);
    std::fflush(stdout);
    bench_causal_pass(reps);
    std::fflush(stdout);
    if (large)
        bench_bandwidth(states, reps, window);
    return 0;
}
