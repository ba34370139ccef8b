// memtirl-problem: writes a benchmark problem (an MDP file and a behaviours
// file) for one of four generators. Single-threaded, no LCM, no state kept
// between runs: the same arguments always write the same two files.
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "memtirl/problem/problem.hpp"

using namespace memtirl::problem;

namespace {

// Exit codes (sysexits.h values, as the project's exit-code table uses).
constexpr int kExitOk = 0;
constexpr int kExitUsage = 64;     // bad option or parameter value
constexpr int kExitSoftware = 70;  // a generator produced an inconsistent problem (a bug)
constexpr int kExitCantCreat = 73; // an output file cannot be created or written

struct Opt {
    const char *name;
    const char *arg;  // nullptr for a flag
    const char *help;
};

const std::vector<Opt> kCommon = {
    {"out", "PREFIX", "write PREFIX.mdp.json and PREFIX.experts.ini"},
    {"mdp-out", "FILE", "the MDP file (memtirl-mdp JSON, docs/mdp.md); with --behaviours-out"},
    {"behaviours-out", "FILE", "the behaviours file (config/experts.ini format)"},
    {"seed", "N", "random seed, 0..2^64-1 (default 1); same seed, same problem"},
    {"discount", "G", "discount in (0, 1]"},
    {"horizon", "T", "demonstration length in steps (the file's horizon), 1..1000000"},
};

const std::map<std::string, std::vector<Opt>> kKinds = {
    {"gridworld",
     {{"size", "N", "N x N cells (default 8)"},
      {"block", "B", "B x B blocks, one indicator feature each; B divides N (default 2: 16 features)"},
      {"slip", "P", "probability that a uniformly random move replaces the chosen one (default 0.3)"},
      {"experts", "E", "number of experts (default 3)"},
      {"nonzero", "K", "non-zero weights per expert, uniform in [-1, 1] (default ceil(0.3 F): 5 of 16)"}}},
    {"highway",
     {{"lanes", "L", "lanes (default 3)"},
      {"cells", "G", "positions per lane, 0 = no car (default 8: 3072 states)"},
      {"car-size", "C", "collision zone = positions G-2C .. G-2 of the agent's lane (default 2)"},
      {"appear", "P1,..,PL", "per-lane probability of a new car (default 0.4,0.6,0.8)"},
      {"lane-success", "P", "success of a lane change at the fast speed (default 0.4)"},
      {"speed-success", "P", "success of a speed change at the fast speed (default 0.8)"},
      {"drivers", "LIST", "experts among fast,safe,demolition (default all three)"}}},
    {"objectworld",
     {{"size", "N", "N x N cells (default 32)"},
      {"inner-colours", "C1", "inner (primary) colours (default 2)"},
      {"outer-colours", "C2", "outer (secondary) colours (default 2)"},
      {"placement", "P", "probability of an object per cell and round (default 0.05)"},
      {"determinism", "P", "probability that the chosen action happens (default 0.7)"},
      {"continuous", nullptr, "distances as features (C1+C2) instead of thresholds ((N-1)(C1+C2))"},
      {"experts", "E", "number of experts (default 2)"},
      {"reward-model", "M", "colours (expert b seeks inner colour b; default) or random"},
      {"nonzero", "K", "random model: non-zero weights per expert (default ceil(0.3 F))"}}},
    {"garnet",
     {{"states", "S", "states (default 100)"},
      {"actions", "A", "actions (default 4)"},
      {"branching", "B", "distinct next states per (s, a) (default 3)"},
      {"features", "F", "features (default 8)"},
      {"feature-type", "T", "onehot (one random feature is 1; default) or uniform (each in [0,1])"},
      {"feature-support", "W", "state-action (default) or state: what the features depend on"},
      {"start", "D", "uniform (default) or random (normalised uniform draws)"},
      {"experts", "E", "number of experts (default 3)"},
      {"nonzero", "K", "non-zero weights per expert, uniform in [-1, 1] (default ceil(0.3 F))"}}},
};

void usage(FILE *out, const std::string &kind = "")
{
    std::fprintf(out,
        "usage: memtirl-problem KIND [options] (--out PREFIX | --mdp-out FILE --behaviours-out FILE)\n"
        "       memtirl-problem [KIND] --help\n"
        "\n"
        "Writes a multi-task IRL benchmark problem: an MDP file that memtirl-solve --mdp,\n"
        "memtirl-experiment --mdp and any reader of docs/mdp.md load, and a behaviours file\n"
        "with one reward-weight vector (one weight per feature) per expert.\n"
        "KIND is one of:\n"
        "  gridworld    Choi & Kim 2012's multi-reward GridWorld (slip, block features)\n"
        "  highway      Choi & Kim 2012's highway (3 lanes, 2 speeds, fast/safe/demolition)\n"
        "  objectworld  Levine et al. 2011's ObjectWorld (coloured objects, distance features)\n"
        "  garnet       random Garnet MDP (S, A, branching, random features)\n"
        "docs/problems.md gives every definition, default and departure from the sources.\n"
        "\ncommon options:\n");
    for (const Opt &o : kCommon)
        std::fprintf(out, "  --%-16s %-8s %s\n", o.name, o.arg ? o.arg : "", o.help);
    std::fprintf(out, "  %-27s this text (with KIND: also that kind's options)\n", "-h, --help");
    for (const auto &[k, opts] : kKinds) {
        if (!kind.empty() && k != kind)
            continue;
        std::fprintf(out, "\n%s options:\n", k.c_str());
        for (const Opt &o : opts)
            std::fprintf(out, "  --%-16s %-8s %s\n", o.name, o.arg ? o.arg : "", o.help);
    }
    std::fprintf(out,
        "\ndefaults of --discount/--horizon: gridworld 0.9/40, highway 0.9/40, objectworld 0.9/8,\n"
        "garnet 0.9/40.\n"
        "\nhighway has no random part: --seed is accepted and changes nothing. A warning is\n"
        "printed when the MDP file exceeds 512 MiB, the limit of the project's reader.\n"
        "\nexit codes: 0 written; 64 bad usage or parameter (nothing written); 70 internal\n"
        "error (an inconsistent problem, a bug); 73 an output file cannot be written\n");
}

class Args {
public:
    std::map<std::string, std::string> values;
    std::string error;

    bool has(const std::string &n) const { return values.count(n) != 0; }

    bool get(const std::string &n, int &out)
    {
        auto it = values.find(n);
        if (it == values.end())
            return true;
        errno = 0;
        char *end = nullptr;
        long v = std::strtol(it->second.c_str(), &end, 10);
        if (it->second.empty() || *end || errno || v < -2147483647L || v > 2147483647L)
            return fail(n, "an integer");
        out = static_cast<int>(v);
        return true;
    }
    bool get(const std::string &n, uint64_t &out)
    {
        auto it = values.find(n);
        if (it == values.end())
            return true;
        errno = 0;
        char *end = nullptr;
        const char *t = it->second.c_str();
        unsigned long long v = std::strtoull(t, &end, 10);
        if (!*t || *t == '-' || *t == '+' || *end || errno)
            return fail(n, "an unsigned 64-bit integer");
        out = v;
        return true;
    }
    bool get(const std::string &n, double &out)
    {
        auto it = values.find(n);
        if (it == values.end())
            return true;
        return parse_double(n, it->second, out);
    }
    bool get(const std::string &n, std::string &out)
    {
        auto it = values.find(n);
        if (it != values.end())
            out = it->second;
        return true;
    }
    bool get(const std::string &n, std::vector<double> &out)
    {
        auto it = values.find(n);
        if (it == values.end())
            return true;
        out.clear();
        for (const std::string &item : split(it->second)) {
            double v;
            if (!parse_double(n, item, v))
                return false;
            out.push_back(v);
        }
        return true;
    }
    bool get(const std::string &n, std::vector<std::string> &out)
    {
        auto it = values.find(n);
        if (it != values.end())
            out = split(it->second);
        return true;
    }

private:
    static std::vector<std::string> split(const std::string &s)
    {
        std::vector<std::string> out;
        size_t i = 0;
        for (;;) {
            size_t j = s.find(',', i);
            out.push_back(s.substr(i, j == std::string::npos ? std::string::npos : j - i));
            if (j == std::string::npos)
                return out;
            i = j + 1;
        }
    }
    bool parse_double(const std::string &n, const std::string &text, double &out)
    {
        errno = 0;
        char *end = nullptr;
        double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end || errno || !std::isfinite(v))
            return fail(n, "a finite number");
        out = v;
        return true;
    }
    bool fail(const std::string &n, const char *what)
    {
        error = "--" + n + ": '" + values[n] + "' is not " + what;
        return false;
    }
};

const Opt *find_opt(const std::vector<Opt> &opts, const std::string &name)
{
    for (const Opt &o : opts)
        if (name == o.name)
            return &o;
    return nullptr;
}

int usage_error(const std::string &msg)
{
    std::fprintf(stderr, "memtirl-problem: %s (see memtirl-problem --help)\n", msg.c_str());
    return kExitUsage;
}

// Helpers below return an exit code, or kGoOn when main should carry on.
constexpr int kGoOn = -1;

/** argv[2..] into @p args, each checked against the common and @p kind options. */
int parse_args(int argc, char **argv, const std::string &kind, const std::vector<Opt> &kind_opts, Args &args)
{
    for (int i = 2; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "-h" || a == "--help")
            return usage(stdout, kind), kExitOk;
        if (a.rfind("--", 0) != 0)
            return usage_error("unexpected argument '" + a + "'");
        std::string name = a.substr(2), value;
        size_t eq = name.find('=');
        bool inline_value = eq != std::string::npos;
        if (inline_value) {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
        }
        const Opt *o = find_opt(kCommon, name);
        if (!o)
            o = find_opt(kind_opts, name);
        if (!o)
            return usage_error("--" + name + " is not an option of " + kind);
        if (args.has(name))
            return usage_error("--" + name + " given twice");
        if (!o->arg) {
            if (inline_value)
                return usage_error("--" + name + " takes no value");
            value = "1";
        } else if (!inline_value) {
            if (i + 1 >= argc)
                return usage_error("--" + name + " needs a value (" + o->arg + ")");
            value = argv[++i];
        }
        args.values[name] = value;
    }
    return kGoOn;
}

/** The two output paths, from --out or from --mdp-out and --behaviours-out. */
int output_paths(Args &args, std::string &mdp_out, std::string &beh_out)
{
    std::string prefix;
    args.get("out", prefix);
    args.get("mdp-out", mdp_out);
    args.get("behaviours-out", beh_out);
    if (!prefix.empty() && (!mdp_out.empty() || !beh_out.empty()))
        return usage_error("give --out or --mdp-out/--behaviours-out, not both");
    if (prefix.empty() && args.has("out"))
        return usage_error("--out needs a non-empty prefix");
    if (!prefix.empty()) {
        mdp_out = prefix + ".mdp.json";
        beh_out = prefix + ".experts.ini";
    }
    if (mdp_out.empty() || beh_out.empty())
        return usage_error("say where to write: --out PREFIX, or --mdp-out FILE and --behaviours-out FILE");
    return kGoOn;
}

int build_gridworld(Args &args, Problem &p)
{
    GridworldParams g;
    std::string err;
    if (!args.get("size", g.size) || !args.get("block", g.block) || !args.get("slip", g.slip) ||
        !args.get("experts", g.experts) || !args.get("nonzero", g.nonzero) ||
        !args.get("seed", g.seed) || !args.get("discount", g.discount) ||
        !args.get("horizon", g.horizon))
        return usage_error(args.error);
    if (args.has("nonzero") && g.nonzero < 0)
        return usage_error("--nonzero must not be negative");
    return make_gridworld(g, p, err) ? kGoOn : usage_error(err);
}

int build_highway(Args &args, Problem &p)
{
    HighwayParams h;
    std::string err;
    uint64_t seed = 0;
    if (!args.get("lanes", h.lanes) || !args.get("cells", h.cells) ||
        !args.get("car-size", h.car_size) || !args.get("appear", h.appear) ||
        !args.get("lane-success", h.lane_success) ||
        !args.get("speed-success", h.speed_success) || !args.get("drivers", h.drivers) ||
        !args.get("seed", seed) || !args.get("discount", h.discount) ||
        !args.get("horizon", h.horizon))
        return usage_error(args.error);
    return make_highway(h, p, err) ? kGoOn : usage_error(err);
}

int build_objectworld(Args &args, Problem &p)
{
    ObjectworldParams o;
    std::string err;
    if (!args.get("size", o.size) || !args.get("inner-colours", o.inner_colours) ||
        !args.get("outer-colours", o.outer_colours) || !args.get("placement", o.placement) ||
        !args.get("determinism", o.determinism) || !args.get("experts", o.experts) ||
        !args.get("reward-model", o.reward_model) || !args.get("nonzero", o.nonzero) ||
        !args.get("seed", o.seed) || !args.get("discount", o.discount) ||
        !args.get("horizon", o.horizon))
        return usage_error(args.error);
    if (args.has("nonzero") && o.nonzero < 0)
        return usage_error("--nonzero must not be negative");
    if (args.has("nonzero") && o.reward_model != "random")
        return usage_error("--nonzero applies to --reward-model random only");
    o.continuous = args.has("continuous");
    return make_objectworld(o, p, err) ? kGoOn : usage_error(err);
}

int build_garnet(Args &args, Problem &p)
{
    GarnetParams g;
    std::string err;
    std::string support = "state-action";
    if (!args.get("states", g.states) || !args.get("actions", g.actions) ||
        !args.get("branching", g.branching) || !args.get("features", g.features) ||
        !args.get("feature-type", g.feature_type) || !args.get("feature-support", support) ||
        !args.get("start", g.start) || !args.get("experts", g.experts) ||
        !args.get("nonzero", g.nonzero) || !args.get("seed", g.seed) ||
        !args.get("discount", g.discount) || !args.get("horizon", g.horizon))
        return usage_error(args.error);
    if (args.has("nonzero") && g.nonzero < 0)
        return usage_error("--nonzero must not be negative");
    if (support == "state")
        g.support = FeatureSupport::kState;
    else if (support != "state-action")
        return usage_error("--feature-support must be state or state-action");
    return make_garnet(g, p, err) ? kGoOn : usage_error(err);
}

/** Checks @p p and writes both files (neither if the behaviours cannot be written). */
int write_problem(const Problem &p, const std::string &kind, const std::string &mdp_out,
                  const std::string &beh_out)
{
    std::string err;
    std::string bad = check_problem(p);
    if (!bad.empty()) {
        std::fprintf(stderr, "memtirl-problem: internal error: %s problem inconsistent: %s\n",
                     kind.c_str(), bad.c_str());
        return kExitSoftware;
    }
    if (!write_mdp(p, mdp_out, err)) {
        std::fprintf(stderr, "memtirl-problem: %s\n", err.c_str());
        return kExitCantCreat;
    }
    if (!write_behaviours(p, beh_out, err)) {
        // An MDP without its behaviours would be mistaken for a complete pair.
        std::remove(mdp_out.c_str());
        std::fprintf(stderr, "memtirl-problem: %s (removed %s)\n", err.c_str(), mdp_out.c_str());
        return kExitCantCreat;
    }
    return kGoOn;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc < 2)
        return usage(stderr), kExitUsage;
    std::string kind = argv[1];
    if (kind == "-h" || kind == "--help")
        return usage(stdout), kExitOk;
    auto kit = kKinds.find(kind);
    if (kit == kKinds.end())
        return usage_error("unknown problem kind '" + kind +
                           "' (gridworld, highway, objectworld, garnet)");
    Args args;
    int rc = parse_args(argc, argv, kind, kit->second, args);
    if (rc != kGoOn)
        return rc;
    std::string mdp_out, beh_out;
    if ((rc = output_paths(args, mdp_out, beh_out)) != kGoOn)
        return rc;

    Problem p;
    if (kind == "gridworld")
        rc = build_gridworld(args, p);
    else if (kind == "highway")
        rc = build_highway(args, p);
    else if (kind == "objectworld")
        rc = build_objectworld(args, p);
    else
        rc = build_garnet(args, p);
    if (rc != kGoOn)
        return rc;

    p.command = "memtirl-problem";
    for (int i = 1; i < argc; ++i)
        p.command += std::string(" ") + argv[i];
    if ((rc = write_problem(p, kind, mdp_out, beh_out)) != kGoOn)
        return rc;
    // The domain reader refuses files above 512 MiB (MDP_FILE_MAX_BYTES);
    // say so now rather than when a learner fails to load the file.
    struct stat st;
    if (stat(mdp_out.c_str(), &st) == 0 && st.st_size > (512LL << 20))
        std::fprintf(stderr, "memtirl-problem: warning: %s is %lld MB; the project's MDP reader "
                             "reads at most 512 MiB\n", mdp_out.c_str(),
                     static_cast<long long>(st.st_size >> 20));
    std::printf("%s: %d states, %d actions, %d features, %d state-action rows, %zu outcomes, "
                "%zu behaviours\nwrote %s\nwrote %s\n",
                kind.c_str(), p.num_states, p.num_actions, p.num_features, p.num_rows(),
                p.next.size(), p.behaviours.size(), mdp_out.c_str(), beh_out.c_str());
    return kExitOk;
}
