// Outputs of memtirl-experiment and the partial files of a sharded sweep.
#include "results.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <tuple>
#include <utility>

#include <sys/stat.h>

#include "figure.hpp"

extern "C" {
#include "memtirl/proc.h"
}

namespace memtirl::experiment {

namespace {

struct Stat {
    double mean = 0, std = 0;
};

Stat summarize(const std::vector<double> &x)
{
    Stat s;
    if (x.empty())
        return s;
    for (double v : x)
        s.mean += v;
    s.mean /= x.size();
    if (x.size() > 1) {
        for (double v : x)
            s.std += (v - s.mean) * (v - s.mean);
        s.std = std::sqrt(s.std / (x.size() - 1));
    }
    return s;
}

// Returns 0, MT_EXIT_CANTCREAT (cannot open) or MT_EXIT_IOERR (a write failed).
int write_csvs(const std::string &out_dir, const std::vector<Run> &runs, int &failures)
{
    const std::string csv = out_dir + "/ile.csv", detail = out_dir + "/ile_detail.csv";
    FILE *f = std::fopen(csv.c_str(), "w");
    FILE *g = std::fopen(detail.c_str(), "w");
    if (!f || !g) {
        std::fprintf(stderr, "memtirl-experiment: cannot write %s: %s\n", out_dir.c_str(), std::strerror(errno));
        if (f)
            std::fclose(f);
        if (g)
            std::fclose(g);
        return MT_EXIT_CANTCREAT;
    }
    std::fprintf(f, "method,n_demos,seed,ile,ile_pct,clusters,ari,seconds\n");
    std::fprintf(g, "method,n_demos,seed,ile,ile_pct,ile_all,ile_all_pct,ile_start,ile_states,clusters,ari,seconds,"
                    "iterations,objective,evd,matched_ile,matched_ile_pct,matched_evd,nmi,fscore,behaviours,cpu_seconds,"
                    "error\n");
    for (const Run &r : runs) {
        if (!r.ok) {
            ++failures;
            std::fprintf(stderr, "memtirl-experiment: %s N=%d seed=%d failed: %s\n", r.method.c_str(), r.n,
                         r.seed, r.error.c_str());
            std::fprintf(f, "%s,%d,%d,nan,nan,0,nan,%.6f\n", r.method.c_str(), r.n, r.seed, r.seconds);
            std::string err = r.error;
            std::replace(err.begin(), err.end(), ',', ';');
            std::replace(err.begin(), err.end(), '"', '\'');
            std::fprintf(g, "%s,%d,%d,nan,nan,nan,nan,nan,0,0,nan,%.6f,0,nan,nan,nan,nan,nan,nan,nan,0,%.6f,\"%s\"\n",
                         r.method.c_str(), r.n, r.seed, r.seconds, r.cpu_seconds, err.c_str());
            continue;
        }
        std::fprintf(f, "%s,%d,%d,%.10g,%.10g,%d,%.10g,%.6f\n", r.method.c_str(), r.n, r.seed, r.ile, r.ile_pct,
                     r.clusters, r.ari, r.seconds);
        std::fprintf(g, "%s,%d,%d,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%d,%.10g,%.6f,%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%.6f,\n",
                     r.method.c_str(), r.n, r.seed, r.ile, r.ile_pct, r.ile_all, r.ile_all_pct, r.ile_start,
                     r.ile_states, r.clusters, r.ari, r.seconds, r.iterations, r.objective, r.evd, r.matched_ile,
                     r.matched_ile_pct, r.matched_evd, r.nmi, r.fscore, r.behaviours, r.cpu_seconds);
    }
    bool ok = std::fclose(f) == 0;
    ok = std::fclose(g) == 0 && ok;
    return ok ? 0 : int(MT_EXIT_IOERR);
}

using Figures = std::pair<std::vector<figure::Series>, std::vector<figure::Series>>;

std::string summary_table(const SweepInfo &info, const std::vector<Run> &runs, Figures &figs)
{
    std::ostringstream tab;
    char line[512];
    std::snprintf(line, sizeof line, "%-8s %5s %23s %19s %13s %9s %15s %9s %19s %19s %13s %13s\n", "method", "N",
                  "ILE mean +- std", "ILE% mean +- std", "clusters", "=B runs", "ARI mean +- std", "seconds",
                  "EVD mean +- std", "matched ILE", "NMI", "F-score");
    tab << line;
    for (const std::string &m : info.methods) {
        figs.first.push_back({figure::paper_name(m), {}, {}, {}, {}});
        figs.second.push_back(figs.first.back());
        for (int n : info.sizes) {
            std::vector<double> ile, pct, cl, ari, sec, evd, mile, nmi, fs;
            int right = 0;
            for (const Run &r : runs)
                if (r.ok && r.method == m && r.n == n) {
                    evd.push_back(r.evd);
                    mile.push_back(r.matched_ile);
                    nmi.push_back(r.nmi);
                    fs.push_back(r.fscore);
                    ile.push_back(r.ile);
                    pct.push_back(r.ile_pct);
                    cl.push_back(r.clusters);
                    ari.push_back(r.ari);
                    sec.push_back(r.seconds);
                    right += r.clusters == info.behaviours;
                }
            Stat si = summarize(ile), sp = summarize(pct), sc = summarize(cl), sa = summarize(ari), ss = summarize(sec);
            Stat se = summarize(evd), sm = summarize(mile), sn = summarize(nmi), sf = summarize(fs);
            std::snprintf(line, sizeof line,
                          "%-8s %5d %11.4g +- %-8.3g %8.3g +- %-8.3g %5.2f +- %-4.2f %4d/%-4zu %6.3f +- %-5.3f %9.3f "
                          "%8.3g +- %-8.3g %8.3g +- %-8.3g %5.3f+-%-5.3f %5.3f+-%-5.3f\n",
                          m.c_str(), n, si.mean, si.std, sp.mean, sp.std, sc.mean, sc.std, right, ile.size(),
                          sa.mean, sa.std, ss.mean, se.mean, se.std, sm.mean, sm.std, sn.mean, sn.std, sf.mean, sf.std);
            tab << line;
            if (!ile.empty())
                for (auto [fig, st] : {std::pair{&figs.first.back(), si}, std::pair{&figs.second.back(), se}}) {
                    fig->x.push_back(n);
                    fig->y.push_back(st.mean);
                    fig->lo.push_back(st.mean - st.std);
                    fig->hi.push_back(st.mean + st.std);
                }
        }
    }
    std::snprintf(line, sizeof line, "%d behaviours, %d seeds, %d steps, start %s; wall time %.1f s on %d threads\n",
                  info.behaviours, info.seeds, info.steps, info.start_name.c_str(), info.wall, info.threads);
    tab << line;
    return tab.str();
}

} // namespace

int write_results(const std::string &out_dir, const SweepInfo &info, const std::vector<Run> &runs)
{
    int failures = 0;
    const int csv_status = write_csvs(out_dir, runs, failures);
    if (csv_status == MT_EXIT_CANTCREAT)
        return csv_status;
    Figures figs;
    const std::string tab = summary_table(info, runs, figs);
    std::fputs(tab.c_str(), stdout);
    FILE *sf = std::fopen((out_dir + "/summary.txt").c_str(), "w");
    if (!sf) {
        std::fprintf(stderr, "memtirl-experiment: cannot write the summary files in %s\n", out_dir.c_str());
        return MT_EXIT_CANTCREAT;
    }
    std::fputs(tab.c_str(), sf);
    if (std::fclose(sf) != 0 || csv_status != 0) {
        std::fprintf(stderr, "memtirl-experiment: writing the outputs failed\n");
        return MT_EXIT_IOERR;
    }
    char title[160];
    std::snprintf(title, sizeof title, "%%s vs number of demonstrations (mean +- std over %d seeds)", info.seeds);
    for (auto [base, what, fig] : {std::tuple{"ile", "ILE", &figs.first}, std::tuple{"evd", "EVD", &figs.second}}) {
        figure::Spec spec;
        char t[200];
        std::snprintf(t, sizeof t, title, what);
        spec.title = t;
        spec.xlabel = "number of demonstrations";
        spec.ylabel = what;
        spec.y_axis = info.plot_axis;
        std::string ferr;
        if (!figure::write(out_dir, base, spec, *fig, info.plot, ferr)) {
            std::fprintf(stderr, "memtirl-experiment: %s\n", ferr.c_str());
            if (ferr.rfind("cannot write", 0) == 0)
                return MT_EXIT_CANTCREAT;
        } else if (info.plot) {
            std::fprintf(stderr, "memtirl-experiment: wrote %s/%s.png and %s.pdf\n", out_dir.c_str(), base, base);
        }
    }
    std::fprintf(stderr, "memtirl-experiment: wrote %s/ile.csv and %s/ile_detail.csv\n", out_dir.c_str(),
                 out_dir.c_str());
    return failures ? MT_EXIT_SOFTWARE : MT_EXIT_OK;
}

} // namespace memtirl::experiment
