// memtirl-experiment: the paper's ILE experiment on the onion MDP or on any
// problem file. For every number of demonstrations N and seed it samples N
// demonstrations from the expert behaviours (N/B each, shuffled, unlabeled;
// hard, epsilon-greedy or Boltzmann experts) or takes them from a file, runs
// each method on the same demonstrations, and writes ile.csv, ile_detail.csv,
// a summary table and a gnuplot figure. Runs go to a small thread pool; each
// run is deterministic.
#include <getopt.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>

#include "experiment.hpp"
#include "figure.hpp"
#include "results.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
#include "memtirl/proc.h"
}

using namespace memtirl;
using namespace memtirl::experiment;

namespace {

void usage(FILE *out)
{
    std::fprintf(out,
        "usage: memtirl-experiment [options]\n"
        "\n"
        "The ILE experiment of the ME-MTIRL paper, on the onion-sorting MDP (default) or on any\n"
        "tabular problem (--mdp). For each N of --n and each seed 1..K it samples N demonstrations\n"
        "of T steps from the expert behaviours (each behaviour N/B of them, start states from the\n"
        "start distribution, shuffled, labels hidden from the learners), or takes the first N of\n"
        "--demos, runs every method of --methods on the same demonstrations and scores the learned\n"
        "rewards and clusters against the true ones.\n"
        "\n"
        "options:\n"
        "  --mdp FILE         problem in the memtirl-mdp JSON format (docs/mdp.md); its discount,\n"
        "                     horizon and start distribution are used (discount 1 = finite\n"
        "                     horizon: finite-horizon values everywhere). Default: the onion MDP\n"
        "  --failure-probs F  onion MDP only: per-action failure probabilities, one 'ActionName p'\n"
        "                     per line (memtirl-sim-calibrate --failures-out; 66 unreadable, 78\n"
        "                     invalid). Default: the paper's 0.05 for every action\n"
        "  --experts FILE     behaviours file, one weight per feature of the MDP (default, onion\n"
        "                     only: %s if it exists, else the embedded published pair)\n"
        "  --expert SPEC      expert model: hard (default; the optimal policy), eps:E (with\n"
        "                     probability E a uniformly random admissible action), boltzmann:B\n"
        "                     (P(a|s) ~ exp(B Q*(s,a))); one model for all behaviours, or\n"
        "                     per behaviour as a list BEHAVIOUR=MODEL with BEHAVIOUR an index or a\n"
        "                     name, e.g. 0=hard,1=boltzmann:20 (unlisted behaviours stay hard)\n"
        "  --demos FILE       demonstrations in the memtirl-trajectories format instead of sampling\n"
        "                     (run N uses the first N; label = index of the behaviour in --experts,\n"
        "                     used only for scoring; default --n: all of them; --steps unused)\n"
        "  --save-demos DIR   also write each sampled set as DIR/demos_n<N>_seed<S>.json (with\n"
        "                     labels), so that --demos can replay it exactly\n"
        "  --instances FILE   per-seed true rewards: a list of behaviours files, one path per line\n"
        "                     (relative to FILE; '#' comments); seed s uses line ((s-1) mod L) + 1\n"
        "  --random-experts B:K  each seed draws B behaviours with K of the F weights non-zero,\n"
        "                     uniform in [-1, 1] (Choi & Kim 2012); replaces --experts\n"
        "  --methods LIST     comma-separated methods (default memtirl); known: %s\n"
        "  --n LIST           numbers of demonstrations (default 2,4,8,16,32,64,128)\n"
        "  --seeds K          seeds 1..K per size (default 10)\n"
        "  --steps T          steps per demonstration (default 50, or the horizon of --mdp, which\n"
        "                     it then replaces)\n"
        "  --out DIR          output folder, created if needed (default experiment-out)\n"
        "  --start MODE       onion only: start distribution of demonstrations and of the ILE:\n"
        "                     single, conveyor-empty-list (default), conveyor, uniform\n"
        "  --threads J        parallel runs (default 2; results do not depend on it)\n"
        "  --max-clusters D   upper bound on behaviours given to the methods (default 6)\n"
        "  --param M:KEY=VAL  method parameter (repeatable), e.g. memtirl:lambda=1\n"
        "  --no-plot          skip gnuplot (the .dat and .gp files are still written)\n"
        "  --plot-axis A      y axis of the figures: linear (default) or symlog (asinh: linear\n"
        "                     near 0, logarithmic far from it); 0 is always drawn as 0\n"
        "  --shard I/N        run only slice I of N of the sweep (0 <= I < N): the runs whose index\n"
        "                     in the order method, N, seed is I modulo N; every run's seeds depend\n"
        "                     only on (method, N, seed), so the slices together are the whole sweep.\n"
        "                     Writes only DIR/partial.txt (all numbers at full precision)\n"
        "  --merge PARTIAL... combine the partials of all N shards of one sweep (partial.txt files or\n"
        "                     the folders holding them, in any order) into the outputs below in\n"
        "                     --out: the same bytes as one unsharded run except the timings (the\n"
        "                     seconds and cpu_seconds columns, the summary's seconds column and\n"
        "                     its wall time, there the shards' sum); docs/deployment.md, section 8;\n"
        "                     only --out and --no-plot go with it. A missing, repeated or foreign\n"
        "                     shard (other options or problem) is refused (65)\n"
        "  -h, --help         this text\n"
        "\n"
        "outputs in DIR (docs/memtirl.md, section 5):\n"
        "  ile.csv            method,n_demos,seed,ile,ile_pct,clusters,ari,seconds (one row per\n"
        "                     run; ile = mean over demonstrations of ||V* - V^piL||_1 over the\n"
        "                     states the expert reaches from the start distribution, ile_pct =\n"
        "                     that as %% of ||V*||_1 there)\n"
        "  ile_detail.csv     the same runs with the all-state and start-weighted ILE, EVD (mean\n"
        "                     start-weighted value loss), matched ILE/EVD (each true behaviour\n"
        "                     against the learned cluster holding most of its demonstrations),\n"
        "                     NMI, pairwise F-score, true behaviours, iterations, objective, CPU\n"
        "                     seconds of the run's learning (cpu_seconds), error\n"
        "  summary.txt        the table printed on stdout (mean +- std per method and N)\n"
        "  ile.dat, ile.gp, ile.png, ile.pdf  figure of the mean ILE over seeds +- one std\n"
        "                     (whole bars) per method (paper names: ME-MTIRL, DPM-BIRL, EM-MLIRL)\n"
        "                     and N, methods offset along x; evd.* the same for the EVD\n"
        "\n"
        "A progress line goes to stderr. Errors in input files name the file and line.\n"
        "exit codes: 0 success; 64 bad command line (also an unknown --expert model); 65 an input\n"
        "file is malformed or does not fit the MDP (--mdp, --demos, --instances and its files), or\n"
        "the partials of --merge do not make one whole sweep; 66 an input file (or a partial)\n"
        "cannot be read; 70 the MDP could not be built, or a run failed (its\n"
        "error is in ile_detail.csv); 73 the output folder or a file in it cannot be created; 74\n"
        "writing the outputs failed; 78 the --experts file is invalid.\n"
        MT_EXIT_SEE_README "\n",
        MEMTIRL_DEFAULT_EXPERTS, [] {
            static std::string s;
            for (const std::string &m : learner::method_names())
                s += (s.empty() ? "" : ", ") + m;
            return s.c_str();
        }());
}

std::vector<std::string> split(const std::string &s, char sep)
{
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, sep))
        out.push_back(item);
    return out;
}

/** Strict: the whole of @p s, an integer in [lo, hi]; says why not on stderr. */
bool parse_int(const std::string &s, int lo, int hi, int &out)
{
    return mt_opt_int("memtirl-experiment", "", s.c_str(), lo, hi, &out) == 0;
}

/** Strict: the whole of @p s, a finite number; says why not on stderr. */
bool parse_double(const std::string &s, double &out)
{
    return mt_opt_double("memtirl-experiment", "", s.c_str(), -HUGE_VAL, HUGE_VAL, 0, &out) == 0;
}

bool make_dir(const std::string &path)
{
    std::string cur;
    for (const std::string &part : split(path, '/')) {
        cur += part + "/";
        if (part.empty())
            continue;
        if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST)
            return false;
    }
    return true;
}

/** --merge: the outputs of an unsharded run from the partials of all shards. */
int merge_main(const std::vector<std::string> &partials, const std::string &out_dir, bool plot, bool other_options)
{
    if (other_options) {
        std::fprintf(stderr, "memtirl-experiment: --merge takes only --out and --no-plot (the sweep's options "
                             "are in the partials)\n");
        return MT_EXIT_USAGE;
    }
    if (partials.empty()) {
        std::fprintf(stderr, "memtirl-experiment: --merge needs the partials of the shards (see --help)\n");
        return MT_EXIT_USAGE;
    }
    SweepInfo info;
    std::vector<Run> runs;
    std::string err;
    int rc = merge_partials(partials, info, runs, err);
    if (rc != MT_EXIT_OK) {
        std::fprintf(stderr, "memtirl-experiment: --merge: %s\n", err.c_str());
        return rc;
    }
    info.plot = info.plot && plot;
    if (!make_dir(out_dir)) {
        std::fprintf(stderr, "memtirl-experiment: cannot create %s: %s\n", out_dir.c_str(), std::strerror(errno));
        return MT_EXIT_CANTCREAT;
    }
    return write_results(out_dir, info, runs);
}

} // namespace

int main(int argc, char **argv)
{
    Config cfg;
    cfg.methods = {"memtirl"};
    cfg.sizes = {2, 4, 8, 16, 32, 64, 128};
    std::string experts_path, out_dir = "experiment-out", start_name = "conveyor-empty-list";
    std::string mdp_path, expert_spec, demos_path, instances_path, failures_path;
    std::string plot_axis = "linear";
    bool merge = false, other_options = false;
    bool experts_given = false, plot = true, start_given = false, steps_given = false, sizes_given = false;
    static const struct option longopts[] = {
        {"experts", required_argument, nullptr, 'e'}, {"methods", required_argument, nullptr, 'm'},
        {"n", required_argument, nullptr, 'n'},       {"seeds", required_argument, nullptr, 's'},
        {"steps", required_argument, nullptr, 'T'},   {"out", required_argument, nullptr, 'o'},
        {"start", required_argument, nullptr, 'S'},   {"threads", required_argument, nullptr, 'j'},
        {"max-clusters", required_argument, nullptr, 'D'}, {"param", required_argument, nullptr, 'p'},
        {"no-plot", no_argument, nullptr, 'P'},       {"plot-axis", required_argument, nullptr, 'A'},       {"help", no_argument, nullptr, 'h'},
        {"mdp", required_argument, nullptr, 'M'},     {"expert", required_argument, nullptr, 'X'},
        {"demos", required_argument, nullptr, 'd'},   {"instances", required_argument, nullptr, 'I'},
        {"failure-probs", required_argument, nullptr, 'F'},
        {"random-experts", required_argument, nullptr, 'R'}, {"save-demos", required_argument, nullptr, 'W'},
        {"shard", required_argument, nullptr, 'Z'},   {"merge", no_argument, nullptr, 'G'},
        {nullptr, 0, nullptr, 0}};
    int c;
    auto bad = [](const char *what) {
        std::fprintf(stderr, "memtirl-experiment: %s (see --help)\n", what);
        return int(MT_EXIT_USAGE);
    };
    while ((c = getopt_long(argc, argv, "h", longopts, nullptr)) != -1) {
        other_options = other_options || (c != 'o' && c != 'P' && c != 'G' && c != 'h');
        switch (c) {
        case 'Z': {
            std::vector<std::string> in = split(optarg, '/');
            if (in.size() != 2 || !parse_int(in[0], 0, 1000000, cfg.shard_index) ||
                !parse_int(in[1], 1, 1000000, cfg.shard_count) || cfg.shard_index >= cfg.shard_count) {
                std::fprintf(stderr, "memtirl-experiment: --shard needs I/N with integers 0 <= I < N (got '%s')\n",
                             optarg);
                return MT_EXIT_USAGE;
            }
            break;
        }
        case 'G': merge = true; break;
        case 'e': experts_path = optarg; experts_given = true; break;
        case 'm':
            cfg.methods = split(optarg, ',');
            if (cfg.methods.empty())
                return bad("--methods needs at least one method");
            for (const std::string &m : cfg.methods)
                if (!learner::make_method(m)) {
                    std::fprintf(stderr, "memtirl-experiment: unknown method '%s'\n", m.c_str());
                    return MT_EXIT_USAGE;
                }
            break;
        case 'n': {
            cfg.sizes.clear();
            for (const std::string &x : split(optarg, ',')) {
                int v;
                if (!parse_int(x, 1, 20000, v))
                    return bad("--n needs comma-separated integers in 1..20000");
                cfg.sizes.push_back(v);
            }
            if (cfg.sizes.empty())
                return bad("--n needs at least one size");
            sizes_given = true;
            break;
        }
        case 's': if (!parse_int(optarg, 1, 100000, cfg.seeds)) return bad("--seeds must be in 1..100000"); break;
        case 'T': if (!parse_int(optarg, 1, 100000, cfg.steps)) return bad("--steps must be in 1..100000"); steps_given = true; break;
        case 'o': out_dir = optarg; break;
        case 'S': start_name = optarg; start_given = true; break;
        case 'M': mdp_path = optarg; break;
        case 'F': failures_path = optarg; break;
        case 'X': expert_spec = optarg; break;
        case 'd': demos_path = optarg; break;
        case 'I': instances_path = optarg; break;
        case 'W': cfg.save_demos_dir = optarg; break;
        case 'R': {
            std::vector<std::string> bk = split(optarg, ':');
            if (bk.size() != 2 || !parse_int(bk[0], 1, 16, cfg.random_experts.behaviours) ||
                !parse_int(bk[1], 1, 4096, cfg.random_experts.nonzero))
                return bad("--random-experts needs B:K with B in 1..16 behaviours and K >= 1 non-zero weights");
            break;
        }
        case 'j': if (!parse_int(optarg, 1, 64, cfg.threads)) return bad("--threads must be in 1..64"); break;
        case 'D': if (!parse_int(optarg, 1, 16, cfg.max_clusters)) return bad("--max-clusters must be in 1..16"); break;
        case 'p': {
            std::string a = optarg;
            size_t colon = a.find(':'), eq = a.find('=');
            if (colon == std::string::npos || eq == std::string::npos || eq < colon)
                return bad("--param needs METHOD:KEY=VALUE");
            double v;
            if (!parse_double(a.substr(eq + 1), v))
                return bad("--param value must be a finite number");
            cfg.params[a.substr(0, colon)][a.substr(colon + 1, eq - colon - 1)] = v;
            break;
        }
        case 'P': plot = false; break;
        case 'A':
            plot_axis = optarg;
            if (plot_axis != "linear" && plot_axis != "symlog")
                return bad("--plot-axis must be linear or symlog");
            break;
        case 'h': usage(stdout); return MT_EXIT_OK;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (merge)
        return merge_main(std::vector<std::string>(argv + optind, argv + argc), out_dir, plot, other_options);
    if (optind < argc) {
        std::fprintf(stderr, "memtirl-experiment: unexpected argument '%s'\n", argv[optind]);
        return MT_EXIT_USAGE;
    }
    if (!mdp_path.empty() && start_given)
        return bad("--start applies to the onion MDP; a problem file (--mdp) has its own start distribution");
    if (!demos_path.empty() && (!instances_path.empty() || cfg.random_experts.behaviours > 0))
        return bad("--demos replays fixed demonstrations; it cannot be combined with --instances or --random-experts");
    if (!instances_path.empty() && cfg.random_experts.behaviours > 0)
        return bad("give either --instances or --random-experts");
    learner::Expected<learner::TabularMdp> mdp = learner::Status::invalid("no MDP");
    if (mdp_path.empty()) {
        int mode = om_start_mode_from_name(start_name.c_str());
        if (mode < 0)
            return bad("unknown --start mode");
        om_params_t failures;
        om_params_default(&failures);
        char err[512];
        if (!failures_path.empty()) {
            if (mt_input_readable("memtirl-experiment", "--failure-probs", failures_path.c_str()) != MT_EXIT_OK)
                return MT_EXIT_NOINPUT;
            if (om_params_read(failures_path.c_str(), &failures, err, sizeof err) != 0) {
                std::fprintf(stderr, "memtirl-experiment: --failure-probs: %s\n", err);
                return MT_EXIT_CONFIG;
            }
        }
        mdp = learner::onion_mdp(mode, 0.99, cfg.steps, &failures);
        if (!mdp) {
            std::fprintf(stderr, "memtirl-experiment: %s\n", mdp.error().c_str());
            return MT_EXIT_SOFTWARE;
        }
    } else {
        mdp = learner::load_mdp(mdp_path);
        if (!mdp) {
            std::fprintf(stderr, "memtirl-experiment: %s\n", mdp.error().c_str());
            return mt_input_readable("memtirl-experiment", "--mdp", mdp_path.c_str()) != MT_EXIT_OK ? MT_EXIT_NOINPUT : MT_EXIT_DATAERR;
        }
        // The demonstrations' length is the problem's horizon unless --steps says otherwise;
        // with discount 1 it is also the horizon of every value.
        if (steps_given)
            mdp->horizon = cfg.steps;
        else
            cfg.steps = mdp->horizon;
        start_name = "from " + mdp_path;
    }
    const int K = mdp->num_features;
    if (!experts_given && mdp_path.empty()) {
        struct stat st;
        if (stat(MEMTIRL_DEFAULT_EXPERTS, &st) == 0)
            experts_path = MEMTIRL_DEFAULT_EXPERTS;
    }
    if (cfg.random_experts.behaviours > 0) {
        if (experts_given)
            return bad("--random-experts draws the behaviours; do not also give --experts");
        if (cfg.random_experts.nonzero > K) {
            std::fprintf(stderr, "memtirl-experiment: --random-experts asks for %d non-zero weights, the MDP has %d features\n",
                         cfg.random_experts.nonzero, K);
            return MT_EXIT_USAGE;
        }
        cfg.experts = memtirl::experiment::truth_for_seed(cfg, K, 1);
    } else if (!instances_path.empty()) {
        FILE *lf = std::fopen(instances_path.c_str(), "r");
        if (!lf) {
            std::fprintf(stderr, "memtirl-experiment: %s: cannot open: %s\n", instances_path.c_str(), std::strerror(errno));
            return MT_EXIT_NOINPUT;
        }
        std::string dir = instances_path.find('/') == std::string::npos
                              ? std::string()
                              : instances_path.substr(0, instances_path.rfind('/') + 1);
        char buf[4096];
        int lineno = 0;
        while (std::fgets(buf, sizeof buf, lf)) {
            ++lineno;
            std::string line = buf;
            if (line.find('#') != std::string::npos)
                line = line.substr(0, line.find('#'));
            size_t b = line.find_first_not_of(" \t\r\n"), e = line.find_last_not_of(" \t\r\n");
            if (b == std::string::npos)
                continue;
            line = line.substr(b, e - b + 1);
            std::string path = line[0] == '/' ? line : dir + line;
            learner::Expected<std::vector<learner::Behaviour>> inst = learner::load_behaviours(path, K);
            if (!inst) {
                std::fprintf(stderr, "memtirl-experiment: %s:%d: instance %zu: %s\n", instances_path.c_str(), lineno,
                             cfg.instances.size() + 1, inst.error().c_str());
                std::fclose(lf);
                return MT_EXIT_DATAERR;
            }
            if (!cfg.instances.empty() && inst->size() != cfg.instances[0].size()) {
                std::fprintf(stderr, "memtirl-experiment: %s:%d: instance has %zu behaviours, the first has %zu\n",
                             instances_path.c_str(), lineno, inst->size(), cfg.instances[0].size());
                std::fclose(lf);
                return MT_EXIT_DATAERR;
            }
            cfg.instances.push_back(std::move(*inst));
        }
        std::fclose(lf);
        if (cfg.instances.empty()) {
            std::fprintf(stderr, "memtirl-experiment: %s: no instances (expected one behaviours file per line)\n",
                         instances_path.c_str());
            return MT_EXIT_DATAERR;
        }
        cfg.experts = cfg.instances[0];
        experts_path = instances_path;
    } else {
        if (!mdp_path.empty() && experts_path.empty())
            return bad("--mdp needs --experts FILE (one weight per feature), --instances or --random-experts");
        learner::Expected<std::vector<learner::Behaviour>> experts = learner::load_behaviours(experts_path, K);
        if (!experts) {
            std::fprintf(stderr, "memtirl-experiment: %s\n", experts.error().c_str());
            return mt_input_readable("memtirl-experiment", "--experts", experts_path.c_str()) != MT_EXIT_OK ? MT_EXIT_NOINPUT : MT_EXIT_CONFIG;
        }
        cfg.experts = *experts;
    }
    {
        std::vector<std::string> names;
        for (const learner::Behaviour &b : cfg.experts)
            names.push_back(b.name);
        learner::Expected<std::vector<learner::ExpertModel>> models = learner::parse_expert_models(expert_spec, names);
        if (!models) {
            std::fprintf(stderr, "memtirl-experiment: --expert: %s\n", models.error().c_str());
            return MT_EXIT_USAGE;
        }
        cfg.expert_models = *models;
    }
    if (!demos_path.empty()) {
        learner::Expected<std::vector<learner::Trajectory>> demos = learner::load_trajectories(demos_path, *mdp);
        if (!demos) {
            std::fprintf(stderr, "memtirl-experiment: %s\n", demos.error().c_str());
            return mt_input_readable("memtirl-experiment", "--demos", demos_path.c_str()) != MT_EXIT_OK ? MT_EXIT_NOINPUT : MT_EXIT_DATAERR;
        }
        for (const learner::Trajectory &t : *demos)
            if (t.label < 0 || t.label >= static_cast<int>(cfg.experts.size())) {
                std::fprintf(stderr,
                             "memtirl-experiment: %s: demonstration %lld has label %d; scoring needs labels "
                             "0..%zu (the behaviours of %s)\n",
                             demos_path.c_str(), static_cast<long long>(t.id), t.label, cfg.experts.size() - 1,
                             experts_path.empty() ? "the embedded defaults" : experts_path.c_str());
                return MT_EXIT_DATAERR;
            }
        cfg.given_demos = std::move(*demos);
        if (!sizes_given)
            cfg.sizes = {static_cast<int>(cfg.given_demos.size())};
        for (int n : cfg.sizes)
            if (n > static_cast<int>(cfg.given_demos.size())) {
                std::fprintf(stderr, "memtirl-experiment: --n %d but %s holds %zu demonstrations\n", n,
                             demos_path.c_str(), cfg.given_demos.size());
                return MT_EXIT_DATAERR;
            }
    }
    // Validate method parameters once, before hours of runs.
    for (const auto &kv : cfg.params) {
        if (std::find(cfg.methods.begin(), cfg.methods.end(), kv.first) == cfg.methods.end()) {
            std::fprintf(stderr, "memtirl-experiment: --param for '%s', which is not in --methods\n", kv.first.c_str());
            return MT_EXIT_USAGE;
        }
    }
    if (!cfg.save_demos_dir.empty() && !cfg.given_demos.empty())
        return bad("--save-demos writes sampled demonstrations; with --demos nothing is sampled");
    if (!cfg.save_demos_dir.empty() && !make_dir(cfg.save_demos_dir)) {
        std::fprintf(stderr, "memtirl-experiment: cannot create %s: %s\n", cfg.save_demos_dir.c_str(), std::strerror(errno));
        return MT_EXIT_CANTCREAT;
    }
    if (!make_dir(out_dir)) {
        std::fprintf(stderr, "memtirl-experiment: cannot create %s: %s\n", out_dir.c_str(), std::strerror(errno));
        return MT_EXIT_CANTCREAT;
    }
    std::fprintf(stderr, "memtirl-experiment: %s, %zu behaviours from %s%s, start %s, methods",
                 mdp_path.empty() ? "onion MDP" : mdp_path.c_str(), cfg.experts.size(),
                 cfg.random_experts.behaviours > 0 ? "--random-experts (fresh per seed)"
                 : experts_path.empty()            ? "the embedded defaults"
                                                   : experts_path.c_str(),
                 cfg.instances.size() > 1 ? " (one instance per seed)" : "", start_name.c_str());
    for (const std::string &m : cfg.methods)
        std::fprintf(stderr, " %s", m.c_str());
    std::fprintf(stderr, ", %zu sizes x %d seeds, %d threads\n", cfg.sizes.size(), cfg.seeds, cfg.threads);

    auto t0 = std::chrono::steady_clock::now();
    std::vector<Run> runs = run_experiment(*mdp, cfg, [&](int done, int total, const Run &r) {
        double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "\r[%4d/%4d] %6.1f s  last: %s N=%d seed=%d %s          ", done, total, el,
                     r.method.c_str(), r.n, r.seed, r.ok ? "" : "FAILED");
        std::fflush(stderr);
    });
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\n");

    SweepInfo info;
    info.methods = cfg.methods;
    info.sizes = cfg.sizes;
    info.seeds = cfg.seeds;
    info.steps = cfg.steps;
    info.behaviours = static_cast<int>(cfg.experts.size());
    info.start_name = start_name;
    info.plot_axis = plot_axis;
    info.plot = plot;
    info.threads = cfg.threads;
    info.wall = wall;
    if (cfg.shard_count == 1)
        return write_results(out_dir, info, runs);
    std::string err;
    if (!write_partial(out_dir, info, cfg, sweep_fingerprint(*mdp, cfg, start_name, expert_spec), runs, err)) {
        std::fprintf(stderr, "memtirl-experiment: %s\n", err.c_str());
        return MT_EXIT_CANTCREAT;
    }
    int failed = 0;
    for (const Run &r : runs)
        if (!r.ok) {
            ++failed;
            std::fprintf(stderr, "memtirl-experiment: %s N=%d seed=%d failed: %s\n", r.method.c_str(), r.n, r.seed,
                         r.error.c_str());
        }
    std::fprintf(stderr, "memtirl-experiment: wrote %s/partial.txt (shard %d/%d: %zu runs, %d failed)\n",
                 out_dir.c_str(), cfg.shard_index, cfg.shard_count, runs.size(), failed);
    return failed ? MT_EXIT_SOFTWARE : MT_EXIT_OK;
}
