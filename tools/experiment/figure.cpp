#include "figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace memtirl::figure {

std::string paper_name(const std::string &id)
{
    if (id == "memtirl")
        return "ME-MTIRL";
    if (id == "dpmbirl")
        return "DPM-BIRL";
    if (id == "emmlirl")
        return "EM-MLIRL";
    return id;
}

namespace {

// Marker, dash and colour per series: distinguishable in colour and in grey print.
struct Style {
    int point, dash;
    const char *colour;
};
const Style kStyles[] = {{7, 1, "#0072B2"}, {5, 2, "#D55E00"}, {9, 3, "#009E73"},
                         {11, 4, "#CC79A7"}, {13, 5, "#E69F00"}, {3, 6, "#000000"}};

std::string gp_quote(const std::string &s)
{
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("''") : std::string(1, c);
    return q + "'";
}

}  // namespace

bool write(const std::string &dir, const std::string &base, const Spec &spec, const std::vector<Series> &series,
           bool draw, std::string &err)
{
    const size_t ns = series.size();
    double ymin = 0, ymax = 0, amax = 0;  // 0 always in range: the axis shows it
    std::ostringstream dat;
    dat << "# x_shifted y lo hi x  (written by memtirl::figure::write)\n";
    for (size_t k = 0; k < ns; ++k) {
        const Series &s = series[k];
        dat << "# " << s.label << "\n";
        // Offsets symmetric about the true x: +-6 % of an octave per series step.
        double shift = (double(k) - 0.5 * double(ns - 1)) * 0.06;
        for (size_t i = 0; i < s.x.size(); ++i) {
            double xs = spec.log2_x ? s.x[i] * std::pow(2.0, shift) : s.x[i] + shift;
            char line[160];
            std::snprintf(line, sizeof line, "%.10g %.10g %.10g %.10g %.10g\n", xs, s.y[i], s.lo[i], s.hi[i], s.x[i]);
            dat << line;
            for (double v : {s.y[i], s.lo[i], s.hi[i]})
                if (std::isfinite(v))
                    ymin = std::min(ymin, v), ymax = std::max(ymax, v), amax = std::max(amax, std::fabs(v));
        }
        dat << "\n\n";
    }
    std::ostringstream gp;
    gp << "# gnuplot script written by memtirl::figure::write (tools/experiment/figure.cpp); run it in this folder.\n"
       << "set encoding utf8\nset grid lc rgb '#dddddd'\nset key top right opaque box\n"
       << "set title " << gp_quote(spec.title) << " noenhanced\n"
       << "set xlabel " << gp_quote(spec.xlabel) << " noenhanced\nset ylabel " << gp_quote(spec.ylabel)
       << " noenhanced\nset format y '%g'\nset xzeroaxis lt -1 lw 1\n";
    if (spec.log2_x) {
        double xmin = 1e300, xmax = 0;
        for (const Series &s : series)
            for (double x : s.x)
                xmin = std::min(xmin, x), xmax = std::max(xmax, x);
        gp << "set logscale x 2\nset format x '%g'\n";
        if (xmax > 0)
            gp << "set xrange [" << xmin / 1.3 << ":" << xmax * 1.3 << "]\n";
    } else {
        gp << "set offsets 0.5, 0.5, 0, 0\n";
    }
    double pad = 0.06 * (ymax - ymin > 0 ? ymax - ymin : 1.0);
    if (spec.y_axis == "symlog") {
        double c = spec.symlog_scale > 0 ? spec.symlog_scale : std::max(amax * 1e-3, 1e-12);
        // asinh(y/c): linear near 0, logarithmic far from it; 0 stays at 0.
        gp << "c = " << c << "\nset nonlinear y via asinh(y/c) inverse c*sinh(y)\n"
           << "set yrange [" << (ymin < 0 ? ymin * 1.3 : 0) << ":" << ymax * 1.5 + c << "]\n";
        // Decade ticks on both sides of 0, as a log axis would have.
        gp << "set ytics (0";
        // The first tick a decade above c, so tick labels do not crowd 0.
        const double first = std::pow(10.0, std::ceil(std::log10(10 * c)));
        for (double t = first; t <= ymax * 1.5 + c; t *= 10)
            gp << ", " << t;
        for (double t = first; t <= -ymin * 1.3; t *= 10)
            gp << ", " << -t;
        // gnuplot 5.4 draws the zero axis of a nonlinear axis at the wrong place: a line at y = 0 instead.
        gp << ")\nunset xzeroaxis\nset arrow from graph 0, first 0 to graph 1, first 0 nohead lt -1 lw 1\n";
    } else {
        gp << "set yrange [" << ymin - (ymin < 0 ? pad : 0) << ":" << ymax + pad << "]\n";
    }
    gp << "set errorbars 1.5\n";
    for (const char *term : {"png", "pdf"}) {
        if (std::string(term) == "png")
            gp << "set terminal pngcairo size 1000,620 font 'DejaVu Sans,12' linewidth 1.5\n";
        else
            gp << "set terminal pdfcairo size 6in,3.7in font 'DejaVu Sans,9' linewidth 1.2\n";
        gp << "set output " << gp_quote(base + "." + term) << "\nplot ";
        for (size_t k = 0; k < ns; ++k) {
            const Style &st = kStyles[k % (sizeof kStyles / sizeof kStyles[0])];
            gp << (k ? ", \\\n     " : "") << gp_quote(base + ".dat") << " index " << k
               << " using 1:2:3:4 with yerrorlines pt " << st.point << " ps 1.3 dt " << st.dash << " lc rgb '"
               << st.colour << "' title " << gp_quote(series[k].label) << " noenhanced";
        }
        gp << "\nunset output\n";
    }
    for (auto [name, text] : {std::pair<std::string, std::string>{base + ".dat", dat.str()}, {base + ".gp", gp.str()}}) {
        std::string path = dir + "/" + name;
        FILE *f = std::fopen(path.c_str(), "w");
        if (!f || std::fputs(text.c_str(), f) < 0 || std::fclose(f) != 0) {
            err = "cannot write " + path;
            return false;
        }
    }
    if (draw) {
        std::string cmd = "cd '" + dir + "' && gnuplot " + base + ".gp";
        int rc = std::system(cmd.c_str());
        if (rc != 0) {
            err = "gnuplot failed on " + dir + "/" + base + ".gp (exit " + std::to_string(rc) +
                  "; apt-get install gnuplot-nox)";
            return false;
        }
    }
    return true;
}

}  // namespace memtirl::figure
