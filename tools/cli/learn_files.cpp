// memtirl learn-files: learns from a problem file and a demonstrations file
// in this process (no daemon, no LCM) and writes the learned model as JSON.
// Kept apart from the LCM client code in memtirl.cpp; main() there only
// dispatches the subcommand here.
#include "learn_files.hpp"

#include <getopt.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "memtirl/proc.h"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/tabular_mdp.hpp"
#include "memtirl/learner/trajectory.hpp"

namespace {

using namespace memtirl::learner;
using Clock = std::chrono::steady_clock;

// From the project's one table (memtirl/proc/exit.h, README.md "Exit codes").
enum LfExit {
    kLfOk = MT_EXIT_OK,
    kLfFailed = MT_EXIT_NEGATIVE,
    kLfUsage = MT_EXIT_USAGE,
    kLfData = MT_EXIT_DATAERR,
    kLfNoInput = MT_EXIT_NOINPUT,
    kLfCantCreate = MT_EXIT_CANTCREAT,
    kLfIo = MT_EXIT_IOERR,
};

void lf_usage(FILE *out)
{
    std::string methods;
    for (const std::string &m : method_names())
        methods += (methods.empty() ? "" : ", ") + m;
    std::fprintf(out,
"Usage: memtirl learn-files --mdp FILE --demos FILE --method M --out FILE\n"
"                           [--param KEY=VALUE]... [--seed S] [--max-clusters K]\n"
"                           [--max-iterations N]\n"
"\n"
"Learns in this process, without memtirl-learner or LCM: reads a problem in the\n"
"memtirl-mdp JSON format and demonstrations in the memtirl-trajectories format\n"
"(docs/mdp.md; labels are ignored), runs the method and writes the model as JSON.\n"
"  --mdp FILE          the problem (discount, horizon, start from the file)\n"
"  --demos FILE        the demonstrations; every one is checked against the MDP\n"
"                      (an error names the file, line and step)\n"
"  --method M          one of: %s\n"
"  --param KEY=VALUE   method parameter (repeatable; each method rejects keys it\n"
"                      does not know), e.g. --param lambda=1\n"
"  --seed S            seed of the run (default 1)\n"
"  --max-clusters K    upper bound on behaviours, or their number for methods that\n"
"                      fix it (default 6)\n"
"  --max-iterations N  0 = the method's default (default 0)\n"
"  --out FILE          the model, JSON ('-' = stdout); written to FILE.tmp and renamed\n"
"\n"
"Output (format \"memtirl-learned-model\", version 1): method, seed, objective,\n"
"iterations, gradient_norm, timings {load_seconds, learn_seconds}, feature_names,\n"
"behaviours [{weights, mixture_weight, demonstrations (ids), policy (optimal action\n"
"per state, -1 where none is admissible; with discount 1 the first step's)}],\n"
"assignments [{id, behaviour}] in file order.\n"
"\n"
"exit codes: 0 success; 1 learning failed; 64 bad command line (also an unknown\n"
"method or parameter); 65 the MDP or demonstrations file is malformed or does not\n"
"fit; 66 an input file cannot be read; 73 the output cannot be created; 74 writing\n"
"it failed. " MT_EXIT_SEE_README "\n",
        methods.c_str());
}

bool lf_parse_int(const char *s, long lo, long hi, long &out)
{
    char *end = nullptr;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (!*s || *end || errno || v < lo || v > hi)
        return false;
    out = v;
    return true;
}

void put_number(FILE *f, double x)
{
    if (std::isfinite(x))
        std::fprintf(f, "%.17g", x);
    else
        std::fputs("null", f);
}

void put_string(FILE *f, const std::string &s)
{
    std::fputc('"', f);
    for (char c : s) {
        if (c == '"' || c == '\\')
            std::fputc('\\', f);
        if (static_cast<unsigned char>(c) < 0x20)
            std::fprintf(f, "\\u%04x", static_cast<unsigned char>(c));
        else
            std::fputc(c, f);
    }
    std::fputc('"', f);
}

bool write_model_json(FILE *f, const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                      const MultiTaskResult &res, const std::string &method, uint64_t seed, double load_s,
                      double learn_s)
{
    std::fprintf(f, "{\n  \"format\": \"memtirl-learned-model\",\n  \"version\": 1,\n  \"method\": ");
    put_string(f, method);
    std::fprintf(f, ",\n  \"seed\": %llu,\n  \"num_states\": %d,\n  \"num_actions\": %d,\n  \"num_features\": %d,\n",
                 static_cast<unsigned long long>(seed), mdp.num_states, mdp.num_actions, mdp.num_features);
    std::fprintf(f, "  \"num_demonstrations\": %zu,\n  \"objective\": ", demos.size());
    put_number(f, res.objective);
    std::fprintf(f, ",\n  \"iterations\": %d,\n  \"gradient_norm\": ", res.iterations);
    put_number(f, res.gradient_norm);
    std::fprintf(f, ",\n  \"timings\": {\"load_seconds\": ");
    put_number(f, load_s);
    std::fprintf(f, ", \"learn_seconds\": ");
    put_number(f, learn_s);
    std::fprintf(f, "},\n  \"feature_names\": [");
    for (size_t k = 0; k < mdp.feature_names.size(); ++k) {
        if (k)
            std::fputs(", ", f);
        put_string(f, mdp.feature_names[k]);
    }
    std::fprintf(f, "],\n  \"behaviours\": [\n");
    for (size_t d = 0; d < res.behaviours.size(); ++d) {
        const LearnedBehaviour &b = res.behaviours[d];
        std::fprintf(f, "    {\"index\": %zu, \"mixture_weight\": ", d);
        put_number(f, b.mixture_weight);
        std::fprintf(f, ",\n     \"weights\": [");
        for (int k = 0; k < b.theta.size(); ++k) {
            if (k)
                std::fputs(", ", f);
            put_number(f, b.theta(k));
        }
        std::fprintf(f, "],\n     \"demonstrations\": [");
        for (size_t q = 0; q < b.demos.size(); ++q)
            std::fprintf(f, "%s%lld", q ? ", " : "", static_cast<long long>(demos[b.demos[q]].id));
        std::fprintf(f, "],\n     \"policy\": [");
        for (size_t s = 0; s < b.policy.size(); ++s)
            std::fprintf(f, "%s%d", s ? ", " : "", static_cast<int>(b.policy[s]));
        std::fprintf(f, "]}%s\n", d + 1 < res.behaviours.size() ? "," : "");
    }
    std::fprintf(f, "  ],\n  \"assignments\": [");
    for (size_t i = 0; i < res.assignment.size(); ++i)
        std::fprintf(f, "%s{\"id\": %lld, \"behaviour\": %d}", i ? ", " : "", static_cast<long long>(demos[i].id),
                     res.assignment[i]);
    std::fprintf(f, "]\n}\n");
    return !std::ferror(f);
}

} // namespace

namespace {

/** What `memtirl learn-files` is told on its command line. */
struct LfOptions {
    std::string mdp_path, demos_path, method, out_path;
    MethodOptions mo;
};

int lf_bad(const std::string &what)
{
    std::fprintf(stderr, "memtirl learn-files: %s (see memtirl learn-files --help)\n", what.c_str());
    return kLfUsage;
}

/** --param KEY=VALUE into @p mo; false (with *code set, the message printed) if malformed. */
bool lf_param(const char *arg, MethodOptions &mo, int *code)
{
    std::string a = arg;
    size_t eq = a.find('=');
    char *end = nullptr;
    if (eq == std::string::npos || eq == 0)
        return *code = lf_bad("--param needs KEY=VALUE"), false;
    errno = 0;
    double x = std::strtod(a.c_str() + eq + 1, &end);
    if (eq + 1 == a.size() || *end || errno || !std::isfinite(x))
        return *code = lf_bad("--param " + a + ": the value must be a finite number"), false;
    mo.params[a.substr(0, eq)] = x;
    return true;
}

/** Reads the options into @p o: -1 to go on, otherwise the exit code (the message is printed). */
int lf_parse_options(int argc, char **argv, LfOptions &o)
{
    static const struct option longopts[] = {
        {"mdp", required_argument, nullptr, 'm'},          {"demos", required_argument, nullptr, 'd'},
        {"method", required_argument, nullptr, 'M'},       {"out", required_argument, nullptr, 'o'},
        {"param", required_argument, nullptr, 'p'},        {"seed", required_argument, nullptr, 's'},
        {"max-clusters", required_argument, nullptr, 'K'}, {"max-iterations", required_argument, nullptr, 'i'},
        {"help", no_argument, nullptr, 'h'},               {nullptr, 0, nullptr, 0}};
    optind = 1;
    int c, code = kLfUsage;
    long v;
    while ((c = getopt_long(argc, argv, "h", longopts, nullptr)) != -1) {
        switch (c) {
        case 'm': o.mdp_path = optarg; break;
        case 'd': o.demos_path = optarg; break;
        case 'M': o.method = optarg; break;
        case 'o': o.out_path = optarg; break;
        case 'p':
            if (!lf_param(optarg, o.mo, &code))
                return code;
            break;
        case 's':
            if (!lf_parse_int(optarg, 0, 2147483647L, v))
                return lf_bad("--seed must be an integer in 0..2147483647");
            o.mo.seed = static_cast<uint64_t>(v);
            break;
        case 'K':
            if (!lf_parse_int(optarg, 1, 16, v))
                return lf_bad("--max-clusters must be in 1..16");
            o.mo.max_clusters = static_cast<int>(v);
            break;
        case 'i':
            if (!lf_parse_int(optarg, 0, 100000000L, v))
                return lf_bad("--max-iterations must be in 0..100000000");
            o.mo.max_iterations = static_cast<int>(v);
            break;
        case 'h': lf_usage(stdout); return kLfOk;
        default: lf_usage(stderr); return kLfUsage;
        }
    }
    if (optind < argc)
        return lf_bad(std::string("unexpected argument '") + argv[optind] + "'");
    if (o.mdp_path.empty() || o.demos_path.empty() || o.method.empty() || o.out_path.empty())
        return lf_bad("--mdp, --demos, --method and --out are required");
    return -1;
}

/** The model as JSON on stdout (--out -) or, through a temporary file, at --out; the exit code. */
int lf_write(const LfOptions &o, const TabularMdp &mdp, const std::vector<Trajectory> &demos,
             const MultiTaskResult &res, double load_s, double learn_s)
{
    if (o.out_path == "-")
        return write_model_json(stdout, mdp, demos, res, o.method, o.mo.seed, load_s, learn_s) ? kLfOk : kLfIo;
    const std::string tmp = o.out_path + ".tmp";
    FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        std::fprintf(stderr, "memtirl learn-files: cannot create %s: %s\n", tmp.c_str(), std::strerror(errno));
        return kLfCantCreate;
    }
    bool ok = write_model_json(f, mdp, demos, res, o.method, o.mo.seed, load_s, learn_s);
    ok = std::fclose(f) == 0 && ok;
    if (!ok || std::rename(tmp.c_str(), o.out_path.c_str()) != 0) {
        std::fprintf(stderr, "memtirl learn-files: cannot write %s: %s\n", o.out_path.c_str(), std::strerror(errno));
        std::remove(tmp.c_str());
        return kLfIo;
    }
    std::fprintf(stderr, "memtirl learn-files: %s found %zu behaviours in %zu demonstrations (%.3f s); wrote %s\n",
                 o.method.c_str(), res.behaviours.size(), demos.size(), learn_s, o.out_path.c_str());
    return kLfOk;
}

} // namespace

int learn_files_main(int argc, char **argv)
{
    LfOptions o;
    const int parsed = lf_parse_options(argc, argv, o);
    if (parsed >= 0)
        return parsed;
    std::unique_ptr<Method> m = make_method(o.method);
    if (!m)
        return lf_bad("unknown method '" + o.method + "'");

    auto t0 = Clock::now();
    Expected<TabularMdp> mdp = load_mdp(o.mdp_path);
    if (!mdp) {
        std::fprintf(stderr, "memtirl learn-files: %s\n", mdp.error().c_str());
        return mt_input_readable("memtirl learn-files", "--mdp", o.mdp_path.c_str()) != MT_EXIT_OK ? kLfNoInput : kLfData;
    }
    Expected<std::vector<Trajectory>> demos = load_trajectories(o.demos_path, *mdp);
    if (!demos) {
        std::fprintf(stderr, "memtirl learn-files: %s\n", demos.error().c_str());
        return mt_input_readable("memtirl learn-files", "--demos", o.demos_path.c_str()) != MT_EXIT_OK ? kLfNoInput : kLfData;
    }
    for (Trajectory &t : *demos)
        t.label = -1; // labels are for evaluation only
    const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();
    t0 = Clock::now();
    Expected<MultiTaskResult> res = m->learn(*mdp, *demos, o.mo, {});
    const double learn_s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!res) {
        std::fprintf(stderr, "memtirl learn-files: %s: %s\n", o.method.c_str(), res.error().c_str());
        return res.status().code() == ErrorCode::kInvalidArgument ? kLfUsage : kLfFailed;
    }
    return lf_write(o, *mdp, *demos, *res, load_s, learn_s);
}
