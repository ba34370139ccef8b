// memtirl-bench-table: turns the ile_detail.csv files of memtirl-experiment
// runs into one Markdown table (median and interquartile range per method and
// N), so docs/benchmarks.md is generated from the measurements and never
// typed by hand. tools/benchmarks.sh calls it once per problem.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "memtirl/proc.h"
}

namespace {

void usage(FILE *out) {
    std::fprintf(out,
        "usage: memtirl-bench-table [--tsv] FILE[@METHOD=LABEL,...]...\n"
        "\n"
        "Reads ile_detail.csv files of memtirl-experiment and prints one Markdown table with a\n"
        "row per (method, N): runs, then median [first quartile, third quartile] over the seeds of\n"
        "EVD (evd), matched ILE (matched_ile), ARI (ari) and pairwise F-score (fscore), the runs\n"
        "whose cluster count equals the true behaviours present (clusters == behaviours), the\n"
        "median cluster count, and the median CPU seconds of a run (cpu_seconds). Rows follow the\n"
        "order of the files, then of the methods in each file, then N ascending. @METHOD=LABEL shows\n"
        "METHOD of that file as LABEL (e.g. emmlirl=emmlirl K=3, for a method run with other\n"
        "parameters).\n"
        "\n"
        "options:\n"
        "  --tsv       tab-separated instead: label, N, runs, failed, EVD, matched ILE, ARI,\n"
        "              F-score medians, right-count runs, median clusters, median CPU seconds\n"
        "  -h, --help  this text\n"
        "\n"
        "exit codes: 0 written; 64 bad command line; 65 a file is not an ile_detail.csv (the\n"
        "message names the file, line and column); 66 a file cannot be read. The meanings are the\n"
        "project's one table (README.md, \"Exit codes\").\n");
}

struct Run {
    double evd, matched_ile, ari, fscore, cpu;
    int clusters, behaviours;
    bool ok;
};

struct Group {
    std::string label;
    int n = 0;
    std::vector<Run> runs;
};

std::vector<std::string> split_csv(const std::string &line) {
    std::vector<std::string> out;
    std::string cur;
    bool quoted = false;
    for (char c : line) {
        if (c == '"') quoted = !quoted;
        else if (c == ',' && !quoted) {
            out.push_back(cur);
            cur.clear();
        } else cur += c;
    }
    out.push_back(cur);
    return out;
}

// Type-7 quantile (linear between order statistics) of sorted values.
double quantile(const std::vector<double> &v, double q) {
    if (v.empty()) return std::nan("");
    const double h = q * static_cast<double>(v.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(h));
    const size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string num(double x) {
    char b[32];
    if (std::isnan(x)) return "-";
    if (x == 0.0) return "0";
    std::snprintf(b, sizeof b, "%.3g", x);
    return b;
}

struct Stat {
    double median, q1, q3;
};

Stat stat_of(const std::vector<Run> &runs, double Run::*field) {
    std::vector<double> v;
    for (const Run &r : runs)
        if (r.ok) v.push_back(r.*field);
    std::sort(v.begin(), v.end());
    return {quantile(v, 0.5), quantile(v, 0.25), quantile(v, 0.75)};
}

std::string cell(const Stat &s) {
    if (std::isnan(s.median)) return "-";
    if (s.q1 == s.q3) return num(s.median);
    return num(s.median) + " [" + num(s.q1) + ", " + num(s.q3) + "]";
}

// Reads one file into groups (appended in first-appearance order). Returns an
// exit code.
int read_file(const std::string &path, const std::map<std::string, std::string> &labels,
              std::vector<Group> &groups) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "memtirl-bench-table: cannot read %s: %s\n", path.c_str(), std::strerror(errno));
        return MT_EXIT_NOINPUT;
    }
    std::string line;
    if (!std::getline(in, line)) {
        std::fprintf(stderr, "memtirl-bench-table: %s:1: empty file, expected the ile_detail.csv header\n",
                     path.c_str());
        return MT_EXIT_DATAERR;
    }
    const std::vector<std::string> head = split_csv(line);
    const char *need[] = {"method", "n_demos", "evd", "matched_ile", "ari", "fscore",
                          "clusters", "behaviours", "cpu_seconds", "error"};
    std::map<std::string, size_t> col;
    for (size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
    for (const char *k : need)
        if (!col.count(k)) {
            std::fprintf(stderr, "memtirl-bench-table: %s:1: no column '%s' (not an ile_detail.csv?)\n",
                         path.c_str(), k);
            return MT_EXIT_DATAERR;
        }
    std::map<std::pair<std::string, int>, size_t> index;
    for (int lineno = 2; std::getline(in, line); ++lineno) {
        if (line.empty()) continue;
        const std::vector<std::string> f = split_csv(line);
        if (f.size() != head.size()) {
            std::fprintf(stderr, "memtirl-bench-table: %s:%d: %zu fields, the header has %zu\n", path.c_str(),
                         lineno, f.size(), head.size());
            return MT_EXIT_DATAERR;
        }
        auto number = [&](const char *k, double &out) {
            const std::string &t = f[col[k]];
            char *end = nullptr;
            out = std::strtod(t.c_str(), &end);
            if (t.empty() || *end != '\0') {
                std::fprintf(stderr, "memtirl-bench-table: %s:%d: column '%s' is not a number: '%s'\n",
                             path.c_str(), lineno, k, t.c_str());
                return false;
            }
            return true;
        };
        Run r{};
        double n = 0, clusters = 0, behaviours = 0;
        if (!number("n_demos", n) || !number("evd", r.evd) || !number("matched_ile", r.matched_ile) ||
            !number("ari", r.ari) || !number("fscore", r.fscore) || !number("clusters", clusters) ||
            !number("behaviours", behaviours) || !number("cpu_seconds", r.cpu))
            return MT_EXIT_DATAERR;
        r.clusters = static_cast<int>(clusters);
        r.behaviours = static_cast<int>(behaviours);
        r.ok = f[col["error"]].empty() && !std::isnan(r.evd);
        const std::string &method = f[col["method"]];
        const auto renamed = labels.find(method);
        const std::string name = renamed == labels.end() ? method : renamed->second;
        auto key = std::make_pair(name, static_cast<int>(n));
        if (!index.count(key)) {
            index[key] = groups.size();
            groups.push_back({name, static_cast<int>(n), {}});
        }
        groups[index[key]].runs.push_back(r);
    }
    return MT_EXIT_OK;
}

} // namespace

int main(int argc, char **argv) {
    bool tsv = false;
    std::vector<Group> groups;
    std::vector<std::pair<std::string, std::map<std::string, std::string>>> files;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            usage(stdout);
            return MT_EXIT_OK;
        }
        if (a == "--tsv") {
            tsv = true;
            continue;
        }
        if (a.size() > 1 && a[0] == '-') {
            std::fprintf(stderr, "memtirl-bench-table: unknown option %s (see --help)\n", a.c_str());
            return MT_EXIT_USAGE;
        }
        const size_t at = a.find('@');
        std::map<std::string, std::string> labels;
        if (at != std::string::npos) {
            std::stringstream spec(a.substr(at + 1));
            std::string pair;
            while (std::getline(spec, pair, ',')) {
                const size_t eq = pair.find('=');
                if (eq == std::string::npos || eq == 0 || eq + 1 == pair.size()) {
                    std::fprintf(stderr, "memtirl-bench-table: '%s' in %s is not METHOD=LABEL\n", pair.c_str(),
                                 a.c_str());
                    return MT_EXIT_USAGE;
                }
                labels[pair.substr(0, eq)] = pair.substr(eq + 1);
            }
        }
        files.emplace_back(a.substr(0, at), labels);
    }
    if (files.empty()) {
        std::fprintf(stderr, "memtirl-bench-table: no input file (see --help)\n");
        return MT_EXIT_USAGE;
    }
    for (const auto &[path, labels] : files) {
        // Groups of one file are sorted by N within each label, in label order.
        std::vector<Group> mine;
        if (int rc = read_file(path, labels, mine); rc != MT_EXIT_OK) return rc;
        std::map<std::string, size_t> order;
        for (const Group &g : mine) order.emplace(g.label, order.size());
        std::stable_sort(mine.begin(), mine.end(), [&](const Group &x, const Group &y) {
            const size_t fx = order[x.label], fy = order[y.label];
            return fx != fy ? fx < fy : x.n < y.n;
        });
        groups.insert(groups.end(), mine.begin(), mine.end());
    }
    if (!tsv) {
        std::printf("| method | N | runs | EVD | matched ILE | ARI | F-score | K right | clusters | CPU s |\n");
        std::printf("|---|---:|---:|---|---|---|---|---:|---:|---:|\n");
    }
    for (const Group &g : groups) {
        int ok = 0, right = 0;
        std::vector<double> cl;
        for (const Run &r : g.runs)
            if (r.ok) {
                ++ok;
                right += r.clusters == r.behaviours;
                cl.push_back(r.clusters);
            }
        std::sort(cl.begin(), cl.end());
        const int total = static_cast<int>(g.runs.size());
        const Stat evd = stat_of(g.runs, &Run::evd), mile = stat_of(g.runs, &Run::matched_ile),
                   ari = stat_of(g.runs, &Run::ari), fs = stat_of(g.runs, &Run::fscore),
                   cpu = stat_of(g.runs, &Run::cpu);
        if (tsv) {
            std::printf("%s\t%d\t%d\t%d\t%.10g\t%.10g\t%.10g\t%.10g\t%d\t%.10g\t%.10g\n", g.label.c_str(), g.n,
                        total, total - ok, evd.median, mile.median, ari.median, fs.median, right,
                        quantile(cl, 0.5), cpu.median);
            continue;
        }
        const std::string runs = ok == total ? std::to_string(total)
                                             : std::to_string(ok) + " (" + std::to_string(total - ok) + " failed)";
        std::printf("| %s | %d | %s | %s | %s | %s | %s | %d/%d | %s | %s |\n", g.label.c_str(), g.n, runs.c_str(),
                    cell(evd).c_str(), cell(mile).c_str(), cell(ari).c_str(), cell(fs).c_str(), right, ok,
                    num(quantile(cl, 0.5)).c_str(), num(cpu.median).c_str());
    }
    return std::fflush(stdout) == 0 ? MT_EXIT_OK : MT_EXIT_IOERR;
}
