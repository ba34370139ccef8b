// L-BFGS (Nocedal & Wright, Alg. 7.4/7.5) with an Armijo backtracking search,
// written as minimisation of -f.
#include "memtirl/learner/lbfgs.hpp"

#include <cmath>
#include <deque>

namespace memtirl::learner {

LbfgsResult lbfgs_maximize(const LbfgsFunction &f, Eigen::VectorXd &x, const LbfgsOptions &opt)
{
    LbfgsResult res;
    const long n = x.size();
    Eigen::VectorXd g(n), gn(n), xn(n), p(n);
    double F = -f(x, g);
    g = -g;
    res.evaluations = 1;
    struct Pair {
        Eigen::VectorXd s, y;
        double rho;
    };
    std::deque<Pair> mem;
    std::vector<double> alpha;
    if (!std::isfinite(F)) {
        res.value = -F;
        res.gradient_norm = INFINITY;
        return res;
    }
    for (res.iterations = 0; res.iterations < opt.max_iterations;) {
        res.gradient_norm = g.lpNorm<Eigen::Infinity>();
        if (res.gradient_norm < opt.gradient_tolerance) {
            res.converged = true;
            break;
        }
        // Two-loop recursion: p = -H g.
        p = -g;
        alpha.assign(mem.size(), 0.0);
        for (long i = (long)mem.size() - 1; i >= 0; --i) {
            alpha[i] = mem[i].rho * mem[i].s.dot(p);
            p -= alpha[i] * mem[i].y;
        }
        if (!mem.empty()) {
            const Pair &last = mem.back();
            p *= last.s.dot(last.y) / last.y.squaredNorm();
        } else {
            p /= std::max(1.0, g.lpNorm<Eigen::Infinity>());
        }
        for (size_t i = 0; i < mem.size(); ++i) {
            double beta = mem[i].rho * mem[i].y.dot(p);
            p += (alpha[i] - beta) * mem[i].s;
        }
        double slope = g.dot(p);
        if (!(slope < 0.0)) {
            mem.clear(); // lost descent: restart from steepest descent
            p = -g / std::max(1.0, g.lpNorm<Eigen::Infinity>());
            slope = g.dot(p);
        }
        double step = 1.0, Fn = 0.0;
        bool ok = false;
        for (int ls = 0; ls < opt.max_line_search; ++ls) {
            xn = x + step * p;
            Fn = -f(xn, gn);
            ++res.evaluations;
            if (std::isfinite(Fn) && Fn <= F + 1e-4 * step * slope) {
                ok = true;
                break;
            }
            step *= 0.5;
        }
        if (!ok) {
            if (!mem.empty()) {
                mem.clear();
                continue;
            }
            break; // no progress possible along steepest descent
        }
        gn = -gn;
        ++res.iterations;
        Pair pr{xn - x, gn - g, 0.0};
        double sy = pr.s.dot(pr.y);
        if (sy > 1e-12 * pr.y.squaredNorm() && sy > 0.0) {
            pr.rho = 1.0 / sy;
            mem.push_back(std::move(pr));
            if ((int)mem.size() > opt.memory)
                mem.pop_front();
        }
        double dF = F - Fn;
        x.swap(xn);
        g.swap(gn);
        F = Fn;
        if (dF <= opt.relative_tolerance * std::max(1.0, std::fabs(F))) {
            res.gradient_norm = g.lpNorm<Eigen::Infinity>();
            res.converged = true;
            break;
        }
    }
    res.value = -F;
    res.gradient_norm = g.lpNorm<Eigen::Infinity>();
    return res;
}

} // namespace memtirl::learner
