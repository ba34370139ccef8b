// Partial results of one shard of a sweep, and their merge. A partial keeps
// every number at full precision (%.17g reads back to the same double), so
// the merged summary and figures are computed from the very values an
// unsharded run would have used.
#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <sys/stat.h>

#include "results.hpp"

extern "C" {
#include "memtirl/proc.h"
}

namespace memtirl::experiment {

namespace {

constexpr const char *kMagic = "memtirl-experiment partial 1";

struct Fnv {
    uint64_t h = 0xcbf29ce484222325ull;
    void bytes(const void *p, size_t n)
    {
        const unsigned char *c = static_cast<const unsigned char *>(p);
        for (size_t i = 0; i < n; ++i)
            h = (h ^ c[i]) * 0x100000001b3ull;
    }
    void str(const std::string &s) { bytes(s.data(), s.size() + 1); }
    template <class T> void pod(const T &v) { bytes(&v, sizeof v); }
    template <class T> void vec(const std::vector<T> &v)
    {
        pod(v.size());
        if (!v.empty())
            bytes(v.data(), v.size() * sizeof(T));
    }
};

void hash_behaviours(Fnv &h, const std::vector<learner::Behaviour> &bs)
{
    h.pod(bs.size());
    for (const learner::Behaviour &b : bs) {
        h.str(b.name);
        h.pod(b.theta.size());
        h.bytes(b.theta.data(), sizeof(double) * static_cast<size_t>(b.theta.size()));
    }
}

std::string join(const std::vector<std::string> &v)
{
    std::string s;
    for (const std::string &x : v)
        s += (s.empty() ? "" : ",") + x;
    return s;
}

std::string one_line(std::string s)
{
    std::replace(s.begin(), s.end(), '\t', ' ');
    std::replace(s.begin(), s.end(), '\n', ' ');
    std::replace(s.begin(), s.end(), '\r', ' ');
    return s;
}

// Keeps empty fields, the last one too (a run without error ends in a tab).
std::vector<std::string> split(const std::string &s, char sep)
{
    std::vector<std::string> out;
    size_t b = 0;
    for (size_t e; (e = s.find(sep, b)) != std::string::npos; b = e + 1)
        out.push_back(s.substr(b, e - b));
    out.push_back(s.substr(b));
    return out;
}

bool to_int(const std::string &s, int &out)
{
    if (s.empty())
        return false;
    errno = 0;
    char *end = nullptr;
    long v = std::strtol(s.c_str(), &end, 10);
    if (errno || *end || v < -2147483647L || v > 2147483647L)
        return false;
    out = static_cast<int>(v);
    return true;
}

bool to_double(const std::string &s, double &out)
{
    if (s.empty())
        return false;
    char *end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return *end == '\0';
}

/** One shard's partial file, as read. */
struct Partial {
    std::string path;
    int index = -1, count = 0, jobs = 0;
    uint64_t fingerprint = 0;
    SweepInfo info;
    std::vector<Run> runs;
};

bool parse_run(const std::vector<std::string> &f, Run &r)
{
    // run job ok method n seed + 19 numbers + error
    if (f.size() != 26 || f[0] != "run" || !to_int(f[1], r.job) || (f[2] != "0" && f[2] != "1") ||
        f[3].empty() || !to_int(f[4], r.n) || !to_int(f[5], r.seed))
        return false;
    r.ok = f[2] == "1";
    r.method = f[3];
    double *d[] = {&r.ile, &r.ile_pct, &r.ile_all, &r.ile_all_pct, &r.ile_start, &r.evd, &r.matched_ile,
                   &r.matched_ile_pct, &r.matched_evd, &r.ari, &r.nmi, &r.fscore, &r.seconds, &r.cpu_seconds,
                   &r.objective};
    for (size_t i = 0; i < 15; ++i)
        if (!to_double(f[6 + i], *d[i]))
            return false;
    int *k[] = {&r.ile_states, &r.clusters, &r.behaviours, &r.iterations};
    for (size_t i = 0; i < 4; ++i)
        if (!to_int(f[21 + i], *k[i]))
            return false;
    r.error = f[25];
    return true;
}

// Fills p from its file; returns an exit code with err naming file and line.
int read_partial(const std::string &arg, Partial &p, std::string &err)
{
    struct stat st;
    p.path = arg;
    if (stat(arg.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
        p.path = arg + "/partial.txt";
    std::ifstream in(p.path);
    if (!in) {
        err = p.path + ": cannot open: " + std::strerror(errno);
        return MT_EXIT_NOINPUT;
    }
    std::string line;
    int lineno = 0;
    auto bad = [&](const std::string &what) {
        err = p.path + ":" + std::to_string(lineno) + ": " + what;
        return int(MT_EXIT_DATAERR);
    };
    if (!std::getline(in, line) || (++lineno, line != kMagic))
        return bad(std::string("not a memtirl-experiment partial (first line must be '") + kMagic + "')");
    bool seen_end = false;
    while (std::getline(in, line)) {
        ++lineno;
        std::vector<std::string> f = split(line, '\t');
        if (line.empty())
            return bad("empty line");
        const std::string &key = f[0];
        if (key == "run") {
            Run r;
            if (!parse_run(f, r))
                return bad("malformed run line (26 tab-separated fields expected)");
            p.runs.push_back(std::move(r));
            continue;
        }
        if (f.size() != 2 && key != "shard")
            return bad("expected KEY<TAB>VALUE");
        bool ok = true;
        if (key == "shard")
            ok = f.size() == 3 && to_int(f[1], p.index) && to_int(f[2], p.count) && p.count >= 1 && p.index >= 0 &&
                 p.index < p.count;
        else if (key == "jobs")
            ok = to_int(f[1], p.jobs) && p.jobs >= 0;
        else if (key == "fingerprint")
            ok = std::sscanf(f[1].c_str(), "%" SCNx64, &p.fingerprint) == 1;
        else if (key == "methods")
            p.info.methods = split(f[1], ',');
        else if (key == "sizes") {
            for (const std::string &x : split(f[1], ',')) {
                int v;
                ok = ok && to_int(x, v);
                p.info.sizes.push_back(v);
            }
        } else if (key == "seeds")
            ok = to_int(f[1], p.info.seeds);
        else if (key == "steps")
            ok = to_int(f[1], p.info.steps);
        else if (key == "behaviours")
            ok = to_int(f[1], p.info.behaviours);
        else if (key == "start")
            p.info.start_name = f[1];
        else if (key == "plot_axis")
            p.info.plot_axis = f[1];
        else if (key == "plot")
            p.info.plot = f[1] == "1";
        else if (key == "threads")
            ok = to_int(f[1], p.info.threads);
        else if (key == "wall")
            ok = to_double(f[1], p.info.wall);
        else if (key == "end")
            seen_end = f[1] == std::to_string(p.runs.size());
        else
            return bad("unknown key '" + key + "'");
        if (!ok)
            return bad("bad value for '" + key + "'");
        if (key == "end")
            break;
    }
    if (!seen_end)
        return bad("truncated: no 'end' line with the number of runs (did the shard finish?)");
    if (p.count == 0 || p.info.methods.empty() || p.info.sizes.empty() || p.info.seeds <= 0)
        return bad("missing shard, methods, sizes or seeds");
    return MT_EXIT_OK;
}

} // namespace

uint64_t sweep_fingerprint(const learner::TabularMdp &mdp, const Config &cfg, const std::string &start_name,
                           const std::string &expert_spec)
{
    Fnv h;
    h.str(join(cfg.methods));
    h.vec(cfg.sizes);
    h.pod(cfg.seeds);
    h.pod(cfg.steps);
    h.pod(cfg.max_clusters);
    // A problem file's path may differ between hosts; its contents are hashed below.
    h.str(start_name.rfind("from ", 0) == 0 ? std::string("from file") : start_name);
    h.str(expert_spec);
    for (const auto &m : cfg.params)
        for (const auto &kv : m.second) {
            h.str(m.first + ":" + kv.first);
            h.pod(kv.second);
        }
    hash_behaviours(h, cfg.experts);
    h.pod(cfg.instances.size());
    for (const auto &inst : cfg.instances)
        hash_behaviours(h, inst);
    h.pod(cfg.random_experts.behaviours);
    h.pod(cfg.random_experts.nonzero);
    h.pod(cfg.given_demos.size());
    for (const learner::Trajectory &t : cfg.given_demos) {
        h.pod(t.label);
        h.vec(t.states);
        h.vec(t.actions);
    }
    h.pod(mdp.num_states);
    h.pod(mdp.num_actions);
    h.pod(mdp.num_features);
    h.pod(mdp.discount);
    h.pod(mdp.horizon);
    h.vec(mdp.row_state);
    h.vec(mdp.row_action);
    h.bytes(mdp.P.valuePtr(), sizeof(double) * static_cast<size_t>(mdp.P.nonZeros()));
    h.bytes(mdp.P.innerIndexPtr(), sizeof(int) * static_cast<size_t>(mdp.P.nonZeros()));
    h.bytes(mdp.phi.data(), sizeof(double) * static_cast<size_t>(mdp.phi.size()));
    h.bytes(mdp.start.data(), sizeof(double) * static_cast<size_t>(mdp.start.size()));
    return h.h;
}

bool write_partial(const std::string &out_dir, const SweepInfo &info, const Config &cfg, uint64_t fingerprint,
                   const std::vector<Run> &runs, std::string &err)
{
    const std::string path = out_dir + "/partial.txt", tmp = path + ".tmp";
    FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        err = "cannot write " + tmp + ": " + std::strerror(errno);
        return false;
    }
    std::vector<std::string> sizes;
    for (int n : info.sizes)
        sizes.push_back(std::to_string(n));
    const int jobs = static_cast<int>(info.methods.size() * info.sizes.size()) * info.seeds;
    std::fprintf(f, "%s\nshard\t%d\t%d\njobs\t%d\nfingerprint\t%016" PRIx64 "\n", kMagic, cfg.shard_index,
                 cfg.shard_count, jobs, fingerprint);
    std::fprintf(f, "methods\t%s\nsizes\t%s\nseeds\t%d\nsteps\t%d\nbehaviours\t%d\nstart\t%s\n", join(info.methods).c_str(),
                 join(sizes).c_str(), info.seeds, info.steps, info.behaviours, one_line(info.start_name).c_str());
    std::fprintf(f, "plot_axis\t%s\nplot\t%d\nthreads\t%d\nwall\t%.17g\n", info.plot_axis.c_str(), info.plot ? 1 : 0,
                 info.threads, info.wall);
    for (const Run &r : runs)
        std::fprintf(f,
                     "run\t%d\t%d\t%s\t%d\t%d\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t"
                     "%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%d\t%d\t%d\t%d\t%s\n",
                     r.job, r.ok ? 1 : 0, r.method.c_str(), r.n, r.seed, r.ile, r.ile_pct, r.ile_all, r.ile_all_pct,
                     r.ile_start, r.evd, r.matched_ile, r.matched_ile_pct, r.matched_evd, r.ari, r.nmi, r.fscore,
                     r.seconds, r.cpu_seconds, r.objective, r.ile_states, r.clusters, r.behaviours, r.iterations,
                     one_line(r.error).c_str());
    std::fprintf(f, "end\t%zu\n", runs.size());
    bool ok = std::fflush(f) == 0 && !std::ferror(f);
    ok = std::fclose(f) == 0 && ok;
    // Renamed into place only when whole, so a merge never reads half a shard.
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        err = "writing " + path + " failed: " + std::strerror(errno);
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

int merge_partials(const std::vector<std::string> &paths, SweepInfo &info, std::vector<Run> &runs, std::string &err)
{
    std::vector<Partial> parts(paths.size());
    for (size_t i = 0; i < paths.size(); ++i) {
        int rc = read_partial(paths[i], parts[i], err);
        if (rc != MT_EXIT_OK)
            return rc;
    }
    const Partial &first = parts.front();
    std::vector<const Partial *> by_index(static_cast<size_t>(first.count), nullptr);
    info = first.info;
    info.wall = 0;
    for (const Partial &p : parts) {
        if (p.fingerprint != first.fingerprint || p.count != first.count || p.jobs != first.jobs) {
            err = p.path + ": shard " + std::to_string(p.index) + "/" + std::to_string(p.count) +
                  " is of another sweep than " + first.path + " (options, problem or shard count differ)";
            return MT_EXIT_DATAERR;
        }
        if (by_index[static_cast<size_t>(p.index)]) {
            err = p.path + ": shard " + std::to_string(p.index) + "/" + std::to_string(p.count) + " is also in " +
                  by_index[static_cast<size_t>(p.index)]->path;
            return MT_EXIT_DATAERR;
        }
        by_index[static_cast<size_t>(p.index)] = &p;
        info.wall += p.info.wall;
    }
    std::string missing;
    for (size_t i = 0; i < by_index.size(); ++i)
        if (!by_index[i])
            missing += (missing.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(first.count);
    if (!missing.empty()) {
        err = "missing shard(s) " + missing + " of the sweep of " + first.path;
        return MT_EXIT_DATAERR;
    }
    runs.assign(static_cast<size_t>(first.jobs), Run{});
    std::vector<char> have(runs.size(), 0);
    for (const Partial &p : parts)
        for (const Run &r : p.runs) {
            if (r.job < 0 || r.job >= first.jobs || r.job % p.count != p.index || have[static_cast<size_t>(r.job)]) {
                err = p.path + ": run of job " + std::to_string(r.job) + " does not belong to shard " +
                      std::to_string(p.index) + "/" + std::to_string(p.count) + " or is repeated";
                return MT_EXIT_DATAERR;
            }
            have[static_cast<size_t>(r.job)] = 1;
            runs[static_cast<size_t>(r.job)] = r;
        }
    for (size_t k = 0; k < have.size(); ++k)
        if (!have[k]) {
            err = by_index[k % by_index.size()]->path + ": job " + std::to_string(k) + " of its shard has no run";
            return MT_EXIT_DATAERR;
        }
    return MT_EXIT_OK;
}

} // namespace memtirl::experiment
