// Figures of method comparisons for papers (memtirl-experiment's ILE and EVD
// figures; reusable by any driver): gnuplot script + data written beside
// each other, drawn to PNG and vector PDF. Methods carry their paper names,
// each its own marker, dash and colour, shifted slightly along x so no curve
// hides another; the y axis is linear or symlog (asinh) and always shows 0
// as 0; error bars are drawn whole (the range covers every bar).
#pragma once

#include <string>
#include <vector>

namespace memtirl::figure {

struct Series {
    std::string label;             // legend text (use paper_name() for method ids)
    std::vector<double> x, y, lo, hi;  // error bar from lo to hi at each x
};

struct Spec {
    std::string title, xlabel, ylabel;
    bool log2_x = true;            // x values are powers of two (numbers of demonstrations)
    std::string y_axis = "linear"; // "linear" or "symlog"
    double symlog_scale = 0;       // symlog: linear within about +-scale; 0 = from the data
};

// "memtirl" -> "ME-MTIRL", "dpmbirl" -> "DPM-BIRL", "emmlirl" -> "EM-MLIRL"; others unchanged.
std::string paper_name(const std::string &method_id);

// Writes DIR/BASE.dat and DIR/BASE.gp; with draw, runs gnuplot for DIR/BASE.png
// and DIR/BASE.pdf. False with err filled on a write or gnuplot failure.
bool write(const std::string &dir, const std::string &base, const Spec &spec, const std::vector<Series> &series,
           bool draw, std::string &err);

}  // namespace memtirl::figure
