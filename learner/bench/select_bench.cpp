// memtirl_select_bench: how well ME-MTIRL chooses the number of behaviours
// (docs/memtirl.md, section 10). For every cell (start distribution, expert
// model, demonstration length, N) and seed it samples N demonstrations of the
// two published onion behaviours from noisy experts, learns with each
// requested selection rule, and prints per cell: the share of runs with the
// true number of clusters, the mean cluster count, ARI and matched ILE.
//
// Expert models (sampled here, seeded, so a seed gives the same data for every
// selection rule):
//   eps:E   epsilon-greedy: with probability E a uniformly random admissible
//           action, else the expert's optimal action;
//   beta:B  Boltzmann over the expert's optimal Q: pi(a|s) ~ exp(B Q*(s,a)).
// Runs are independent; --threads spreads them over a pool; output order and
// content do not depend on it (except the seconds column).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/metrics.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/solvers.hpp"

extern "C" {
#include "memtirl/mdp_file.h"
#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"
}

using namespace memtirl::learner;

namespace {

struct Expert {
    std::string name;
    bool boltzmann = false;
    double param = 0.0; // epsilon or beta
};

struct Cell {
    int start = 0; // index into starts
    int expert = 0, steps = 0, n = 0;
};

struct RunOut {
    int clusters = 0, iterations = 0, truth = 0;
    double ari = 0.0, ile = 0.0, cpu = 0.0, objective = 0.0, oracle = 0.0;
    bool ok = false;
    std::string error;
};

double thread_cpu()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

std::vector<std::string> split(const std::string &s)
{
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string x;
    while (std::getline(ss, x, ','))
        if (!x.empty())
            out.push_back(x);
    return out;
}

// Choi & Kim's multi-reward GridWorld, minimal: 8 x 8 cells, 4 moves, the
// intended move with 1 - slip, each other direction with slip / 3 (off the
// grid: stay), phi(s,a,s') = one-hot of the 2 x 2 block of s (16 features),
// discount 0.9, uniform start. Written here until tools/problem's generator
// is merged.
TabularMdp gridworld(double slip)
{
    const int W = 8, S = W * W, A = 4, K = 16;
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    std::vector<mdp_file_row_t> rows;
    std::vector<int32_t> next;
    std::vector<double> prob, phi;
    for (int s = 0; s < S; ++s)
        for (int a = 0; a < A; ++a) {
            std::map<int, double> out;
            for (int m = 0; m < A; ++m) {
                int x = s % W + dx[m], y = s / W + dy[m];
                int t = (x < 0 || y < 0 || x >= W || y >= W) ? s : y * W + x;
                out[t] += m == a ? 1.0 - slip : slip / 3.0;
            }
            rows.push_back({s, a, static_cast<int32_t>(next.size()), static_cast<int32_t>(out.size())});
            int block = (s / W / 2) * (W / 2) + (s % W) / 2;
            for (const auto &o : out) {
                next.push_back(o.first);
                prob.push_back(o.second);
                for (int k = 0; k < K; ++k)
                    phi.push_back(k == block ? 1.0 : 0.0);
            }
        }
    std::vector<double> start(S, 1.0 / S);
    mdp_file_t f{};
    f.num_states = S;
    f.num_actions = A;
    f.num_features = K;
    f.discount = 0.9;
    f.horizon = 40;
    f.start = start.data();
    f.num_rows = static_cast<int32_t>(rows.size());
    f.rows = rows.data();
    f.num_outcomes = static_cast<int32_t>(next.size());
    f.outcome_next = next.data();
    f.outcome_prob = prob.data();
    f.outcome_phi = phi.data();
    Expected<TabularMdp> m = mdp_from_file(f);
    return m ? *m : TabularMdp{};
}

// B reward vectors with 5 of 16 weights non-zero, uniform in [-1, 1].
std::vector<Eigen::VectorXd> gridworld_rewards(int B, uint64_t seed)
{
    om_rng_t rng;
    om_rng_seed(&rng, seed);
    std::vector<Eigen::VectorXd> out;
    for (int b = 0; b < B; ++b) {
        Eigen::VectorXd th = Eigen::VectorXd::Zero(16);
        for (int q = 0; q < 5;) {
            int k = static_cast<int>(om_rng_below(&rng, 16));
            if (th(k) != 0.0)
                continue;
            th(k) = 2.0 * om_rng_uniform(&rng) - 1.0;
            if (th(k) != 0.0)
                ++q;
        }
        out.push_back(th);
    }
    return out;
}

// One demonstration per call from a noisy version of an expert.
Trajectory sample_noisy(const TabularMdp &m, const ValueFunction &vf, const Expert &e, int steps,
                        om_rng_t *rng)
{
    Trajectory t;
    int s = om_rng_categorical(rng, m.start.data(), m.num_states);
    t.states.push_back(s);
    std::vector<double> w;
    for (int k = 0; k < steps; ++k) {
        const int r0 = m.state_row_begin[s], r1 = m.state_row_begin[s + 1];
        int r = m.row_of(s, vf.policy[s]);
        if (e.boltzmann) {
            w.assign(r1 - r0, 0.0);
            double mx = -1e300;
            for (int q = r0; q < r1; ++q)
                mx = std::max(mx, vf.Q(q));
            for (int q = r0; q < r1; ++q)
                w[q - r0] = std::exp(e.param * (vf.Q(q) - mx));
            r = r0 + om_rng_categorical(rng, w.data(), r1 - r0);
        } else if (om_rng_uniform(rng) < e.param) {
            r = r0 + static_cast<int>(om_rng_below(rng, static_cast<uint32_t>(r1 - r0)));
        }
        const int *outer = m.P.outerIndexPtr(), *inner = m.P.innerIndexPtr();
        const double *prob = m.P.valuePtr();
        int j = outer[r] + om_rng_categorical(rng, prob + outer[r], outer[r + 1] - outer[r]);
        t.actions.push_back(m.row_action[r]);
        s = inner[j];
        t.states.push_back(s);
    }
    return t;
}

int usage(int code)
{
    std::fprintf(code ? stderr : stdout,
                 "usage: memtirl_select_bench [options]\n"
                 "  --starts LIST     onion start distributions: default (conveyor, empty list),\n"
                 "                    single, conveyor, uniform (default: default,uniform)\n"
                 "  --experts LIST    eps:E and beta:B items (default: eps:0,eps:0.1,eps:0.2,beta:5,beta:20)\n"
                 "  --steps LIST      demonstration lengths (default: 5,10,50)\n"
                 "  --n LIST          numbers of demonstrations (default: 2,4,8,16,32,64)\n"
                 "  --seeds K         seeds 1..K per cell (default 5)\n"
                 "  --selection LIST  ME-MTIRL selection rules: evidence, lambda (default: lambda,evidence)\n"
                 "  --param KEY=VAL   extra ME-MTIRL parameter for every run (repeatable)\n"
                 "  --threads T       worker threads (default 1)\n"
                 "  --max-clusters D  ME-MTIRL's starting (largest) number of clusters (default 6)\n"
                 "  --gridworld       Choi & Kim's 8x8 GridWorld (slip 0.3, 2x2-block features,\n"
                 "                    3 experts with 5 of 16 weights non-zero, uniform start) instead\n"
                 "                    of the onion MDP; every seed is a new random instance;\n"
                 "                    --starts is ignored\n"
                 "  --runs            also print one line per run (J = the objective reached)\n"
                 "  --oracle          with --runs: also J of the true partition (J_true > J means\n"
                 "                    the search missed a better optimum; J_true < J, the criterion\n"
                 "                    prefers the found clustering)\n"
                 "Prints one line per (cell, selection): runs with the true number of clusters\n"
                 "(B = behaviours that contributed a demonstration), mean clusters,\n"
                 "mean ARI, mean matched ILE (docs/memtirl.md), mean CPU seconds per run.\n"
                 "Exit codes: 0 ok, 1 a run failed, 2 bad usage.\n");
    return code;
}

/** Everything the command line says; experts parsed from experts_s. */
struct Config {
    std::vector<std::string> starts{"default", "uniform"}, selections{"lambda", "evidence"};
    std::vector<std::string> experts_s{"eps:0", "eps:0.1", "eps:0.2", "beta:5", "beta:20"};
    std::vector<int> steps_l{5, 10, 50}, ns{2, 4, 8, 16, 32, 64};
    int seeds = 5, threads = 1, max_clusters = 6;
    bool per_run = false, oracle = false, grid = false;
    std::map<std::string, double> extra;
    std::vector<Expert> experts;
};

/** What every run shares: the MDPs, the true rewards and their policies, the cells. */
struct Setup {
    std::vector<TabularMdp> mdps;
    std::vector<Eigen::VectorXd> truth;
    std::vector<std::vector<ValueFunction>> vfs;
    std::vector<Cell> cells;
};

// The helpers below return an exit code, or kGoOn when main should carry on.
constexpr int kGoOn = -1;

int parse_args(int argc, char **argv, Config &cfg)
{
    for (int a = 1; a < argc; ++a) {
        std::string o = argv[a];
        auto val = [&]() -> std::string {
            if (a + 1 >= argc) {
                std::fprintf(stderr, "memtirl_select_bench: %s needs a value\n", o.c_str());
                std::exit(usage(2));
            }
            return argv[++a];
        };
        auto ints = [&](const std::string &s) {
            std::vector<int> v;
            for (const std::string &x : split(s)) {
                char *end = nullptr;
                long q = std::strtol(x.c_str(), &end, 10);
                if (*end || q < 1 || q > 100000) {
                    std::fprintf(stderr, "memtirl_select_bench: bad number '%s'\n", x.c_str());
                    std::exit(usage(2));
                }
                v.push_back(static_cast<int>(q));
            }
            return v;
        };
        if (o == "--starts")
            cfg.starts = split(val());
        else if (o == "--experts")
            cfg.experts_s = split(val());
        else if (o == "--steps")
            cfg.steps_l = ints(val());
        else if (o == "--n")
            cfg.ns = ints(val());
        else if (o == "--seeds")
            cfg.seeds = ints(val()).at(0);
        else if (o == "--max-clusters")
            cfg.max_clusters = ints(val()).at(0);
        else if (o == "--threads")
            cfg.threads = ints(val()).at(0);
        else if (o == "--selection")
            cfg.selections = split(val());
        else if (o == "--runs")
            cfg.per_run = true;
        else if (o == "--oracle")
            cfg.oracle = cfg.per_run = true;
        else if (o == "--gridworld")
            cfg.grid = true;
        else if (o == "--param") {
            std::string kv = val();
            size_t eq = kv.find('=');
            char *end = nullptr;
            double x = eq == std::string::npos ? 0.0 : std::strtod(kv.c_str() + eq + 1, &end);
            if (eq == std::string::npos || !end || *end) {
                std::fprintf(stderr, "memtirl_select_bench: --param wants KEY=NUMBER, got '%s'\n", kv.c_str());
                return usage(2);
            }
            cfg.extra[kv.substr(0, eq)] = x;
        } else if (o == "--help" || o == "-h")
            return usage(0);
        else {
            std::fprintf(stderr, "memtirl_select_bench: unknown option '%s'\n", o.c_str());
            return usage(2);
        }
    }
    return kGoOn;
}

int parse_experts(Config &cfg)
{
    for (const std::string &s : cfg.experts_s) {
        Expert e;
        e.name = s;
        size_t c = s.find(':');
        char *end = nullptr;
        e.param = c == std::string::npos ? -1.0 : std::strtod(s.c_str() + c + 1, &end);
        e.boltzmann = s.compare(0, c, "beta") == 0;
        if (c == std::string::npos || !end || *end || e.param < 0.0 ||
            !(e.boltzmann || s.compare(0, c, "eps") == 0) || (!e.boltzmann && e.param > 1.0)) {
            std::fprintf(stderr, "memtirl_select_bench: bad expert '%s'\n", s.c_str());
            return usage(2);
        }
        cfg.experts.push_back(e);
    }
    return kGoOn;
}

/** The MDPs (one per start, or the gridworld), the selections checked, the true rewards, the cells. */
int make_setup(Config &cfg, Setup &su)
{
    if (cfg.grid) {
        cfg.starts = {"grid"};
        su.mdps.push_back(gridworld(0.3));
    }
    for (const std::string &s : cfg.grid ? std::vector<std::string>{} : cfg.starts) {
        int mode = s == "default"    ? OM_START_CONVEYOR_EMPTY_LIST
                   : s == "single"   ? OM_START_SINGLE
                   : s == "conveyor" ? OM_START_CONVEYOR
                   : s == "uniform"  ? OM_START_UNIFORM
                                     : -1;
        if (mode < 0) {
            std::fprintf(stderr, "memtirl_select_bench: unknown start '%s'\n", s.c_str());
            return usage(2);
        }
        Expected<TabularMdp> m = onion_mdp(mode);
        if (!m) {
            std::fprintf(stderr, "memtirl_select_bench: %s\n", m.error().c_str());
            return 1;
        }
        su.mdps.push_back(std::move(*m));
    }
    for (const std::string &s : cfg.selections)
        if (s != "evidence" && s != "lambda") {
            std::fprintf(stderr, "memtirl_select_bench: unknown selection '%s'\n", s.c_str());
            return usage(2);
        }
    Expected<std::vector<Behaviour>> bs = load_behaviours("");
    if (!bs)
        return std::fprintf(stderr, "memtirl_select_bench: %s\n", bs.error().c_str()), 1;
    for (const Behaviour &b : *bs)
        su.truth.push_back(b.theta);
    su.vfs.resize(su.mdps.size());
    for (size_t q = 0; q < su.mdps.size() && !cfg.grid; ++q)
        for (const Eigen::VectorXd &th : su.truth)
            su.vfs[q].push_back(*optimal_policy(su.mdps[q], th));
    for (int s = 0; s < (int)cfg.starts.size(); ++s)
        for (int e = 0; e < (int)cfg.experts.size(); ++e)
            for (int T : cfg.steps_l)
                for (int n : cfg.ns)
                    su.cells.push_back({s, e, T, n});
    return kGoOn;
}

/** Fills @p r with the scores of a learned model against the truth (and the oracle's J). */
void score_run(const Config &cfg, const TabularMdp &m, const std::vector<Eigen::VectorXd> &truth_run,
               const std::vector<Trajectory> &demos, const MemtirlOptions &opt, const MultiTaskResult &res,
               RunOut &r)
{
    std::vector<int> labels;
    for (const Trajectory &t : demos)
        labels.push_back(t.label);
    std::vector<Eigen::VectorXd> learned;
    for (const LearnedBehaviour &lb : res.behaviours)
        learned.push_back(lb.theta);
    r.clusters = static_cast<int>(res.behaviours.size());
    r.objective = res.objective;
    r.iterations = res.iterations;
    r.ari = *adjusted_rand_index(labels, res.assignment);
    Expected<Ile> ile = mean_inverse_learning_error(m, truth_run, labels, learned, res.assignment);
    if (!ile) {
        r.error = ile.error();
        return;
    }
    r.ile = ile->ile;
    if (cfg.oracle) {
        // The score of the true partition, each true group fitted alone.
        Expected<double> sc = memtirl_partition_score(m, demos, labels, opt);
        if (!sc)
            r.error = sc.error();
        else
            r.oracle = *sc;
    }
    r.ok = r.error.empty();
}

/** Run @p j: cell j / (selections * seeds), then selection, then seed. */
RunOut run_one(const Config &cfg, const Setup &su, size_t j)
{
    const int S = static_cast<int>(cfg.selections.size()), seeds = cfg.seeds;
    const Cell &c = su.cells[j / (S * seeds)];
    const int sel = static_cast<int>((j / seeds) % S);
    const int seed = static_cast<int>(j % seeds) + 1;
    const TabularMdp &m = su.mdps[c.start];
    om_rng_t rng;
    // Same data for every selection rule of a cell and seed.
    // and for every invocation that contains this cell.
    uint64_t h = 1469598103934665603ull; // FNV-1a over the cell's description
    std::string key = cfg.starts[c.start] + "/" + cfg.experts[c.expert].name + "/" + std::to_string(c.steps) +
                      "/" + std::to_string(c.n) + "/" + std::to_string(seed);
    for (char ch : key)
        h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
    om_rng_seed(&rng, h);
    std::vector<Eigen::VectorXd> truth_run = su.truth;
    std::vector<ValueFunction> vf_run;
    if (cfg.grid) {
        truth_run = gridworld_rewards(3, 1000 + static_cast<uint64_t>(seed));
        for (const Eigen::VectorXd &th : truth_run)
            vf_run.push_back(*optimal_policy(m, th));
    }
    const std::vector<ValueFunction> &vf = cfg.grid ? vf_run : su.vfs[c.start];
    const int B = static_cast<int>(truth_run.size());
    RunOut r;
    r.truth = std::min(B, c.n);
    std::vector<Trajectory> demos;
    for (int i = 0; i < c.n; ++i) {
        int b = i % B;
        demos.push_back(sample_noisy(m, vf[b], cfg.experts[c.expert], c.steps, &rng));
        demos.back().label = b;
        demos.back().id = i;
    }
    MethodOptions mo;
    mo.max_clusters = cfg.max_clusters;
    mo.seed = static_cast<uint64_t>(seed);
    mo.params = cfg.extra;
    mo.params["selection"] = cfg.selections[sel] == "evidence" ? 1.0 : 0.0;
    Expected<MemtirlOptions> opt = memtirl_options_from(mo);
    if (!opt) {
        r.error = opt.error();
        return r;
    }
    double t0 = thread_cpu();
    Expected<MultiTaskResult> res = memtirl_learn(m, demos, *opt);
    r.cpu = thread_cpu() - t0;
    if (!res) {
        r.error = res.error();
        return r;
    }
    score_run(cfg, m, truth_run, demos, *opt, *res, r);
    return r;
}

/** The table (and with --runs the per-run lines); the number of failed runs. */
int print_table(const Config &cfg, const Setup &su, const std::vector<RunOut> &out)
{
    const int S = static_cast<int>(cfg.selections.size()), seeds = cfg.seeds;
    int failed = 0;
    std::printf("%-8s %-9s %5s %4s %-7s %6s %8s %6s %9s %7s\n", "start", "expert", "steps", "N", "select",
                "=B", "clusters", "ARI", "ILE", "cpu_s");
    for (size_t ci = 0; ci < su.cells.size(); ++ci)
        for (int sel = 0; sel < S; ++sel) {
            const Cell &c = su.cells[ci];
            int good = 0, ok = 0;
            double cl = 0, ari = 0, ile = 0, cpu = 0;
            for (int sd = 0; sd < seeds; ++sd) {
                const RunOut &r = out[(ci * S + sel) * seeds + sd];
                if (!r.ok) {
                    ++failed;
                    std::fprintf(stderr, "run failed: %s\n", r.error.c_str());
                    continue;
                }
                ++ok;
                good += r.clusters == r.truth;
                cl += r.clusters;
                ari += r.ari;
                ile += r.ile;
                cpu += r.cpu;
                if (cfg.per_run)
                    std::printf("  run %s %s T=%d N=%d %s seed=%d clusters=%d ari=%.3f ile=%.4g J=%.6g J_true=%.6g it=%d cpu=%.3f\n",
                                cfg.starts[c.start].c_str(), cfg.experts[c.expert].name.c_str(), c.steps, c.n,
                                cfg.selections[sel].c_str(), sd + 1, r.clusters, r.ari, r.ile, r.objective, r.oracle, r.iterations, r.cpu);
            }
            if (!ok)
                continue;
            std::printf("%-8s %-9s %5d %4d %-7s %3d/%-2d %8.2f %6.3f %9.4g %7.3f\n", cfg.starts[c.start].c_str(),
                        cfg.experts[c.expert].name.c_str(), c.steps, c.n, cfg.selections[sel].c_str(), good, ok,
                        cl / ok, ari / ok, ile / ok, cpu / ok);
        }
    return failed;
}

} // namespace

int main(int argc, char **argv)
{
    Config cfg;
    Setup su;
    int rc = parse_args(argc, argv, cfg);
    if (rc == kGoOn)
        rc = parse_experts(cfg);
    if (rc == kGoOn)
        rc = make_setup(cfg, su);
    if (rc != kGoOn)
        return rc;
    const size_t total = su.cells.size() * cfg.selections.size() * cfg.seeds;
    std::vector<RunOut> out(total);
    std::atomic<size_t> next{0};
    auto work = [&]() {
        for (size_t j; (j = next++) < total;)
            out[j] = run_one(cfg, su, j);
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, cfg.threads); ++t)
        pool.emplace_back(work);
    for (std::thread &t : pool)
        t.join();
    return print_table(cfg, su, out) ? 1 : 0;
}
