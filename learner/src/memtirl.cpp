// ME-MTIRL: block-coordinate ascent on J(theta, v) (docs/memtirl.md).
#include "memtirl/learner/memtirl.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "demo_set.hpp"
#include "memtirl/learner/lbfgs.hpp"
#include "method_factories.hpp"

extern "C" {
#include "memtirl/trajectory.h"
}

namespace memtirl::learner {

namespace {

double prior_precision(double sigma) { return sigma > 0.0 ? 1.0 / (sigma * sigma) : 0.0; }

// lambda * sum_d pi_d log pi_d, with 0 log 0 = 0.
double entropy_term(const Eigen::VectorXd &pi, double lambda)
{
    double e = 0.0;
    for (int d = 0; d < pi.size(); ++d)
        if (pi(d) > 0.0)
            e += pi(d) * std::log(pi(d));
    return lambda * e;
}

// Log-likelihoods (D x N) of every demo under every cluster's theta.
Status all_log_likelihoods(TrajectoryMaxEnt &engine, const DemoSet &ds, const Eigen::MatrixXd &theta,
                           Eigen::MatrixXd &ll)
{
    ll.resize(theta.cols(), ds.n);
    for (int d = 0; d < theta.cols(); ++d) {
        Status st = engine.backward(theta.col(d), ds.max_steps);
        if (!st)
            return st;
        ll.row(d) = demo_log_likelihoods(engine, ds).transpose();
    }
    return Status::ok();
}

double objective_from(const Eigen::MatrixXd &ll, const Eigen::MatrixXd &v, const Eigen::MatrixXd &theta,
                      double lambda, double sigma)
{
    const double n = static_cast<double>(v.cols());
    Eigen::VectorXd pi = v.rowwise().sum() / n;
    return (v.cwiseProduct(ll).sum() - 0.5 * prior_precision(sigma) * theta.squaredNorm()) / n +
           entropy_term(pi, lambda);
}

Status check_v(const Eigen::MatrixXd &v, int D, int N)
{
    if (v.rows() != D || v.cols() != N)
        return Status::invalid("v must be D x N");
    if (!v.allFinite() || v.minCoeff() < 0.0)
        return Status::invalid("v must be finite and non-negative");
    for (int i = 0; i < N; ++i)
        if (std::fabs(v.col(i).sum() - 1.0) > 1e-9)
            return Status::invalid("every column of v must sum to 1");
    return Status::ok();
}

// k-means++ seeding (Arthur & Vassilvitskii) on per-step feature counts,
// then each demo goes mostly to its nearest centre.
Eigen::MatrixXd initial_assignment(const DemoSet &ds, int D, om_rng_t *rng)
{
    const int N = ds.n;
    Eigen::MatrixXd X = ds.F;
    for (int i = 0; i < N; ++i)
        X.col(i) /= std::max(1, ds.steps[i]);
    std::vector<int> centres{static_cast<int>(om_rng_below(rng, N))};
    Eigen::VectorXd dist(N);
    for (int i = 0; i < N; ++i)
        dist(i) = (X.col(i) - X.col(centres[0])).squaredNorm();
    while ((int)centres.size() < D) {
        int c = om_rng_categorical(rng, dist.data(), N);
        if (c < 0) // every demo coincides with a centre: pick any unused one
            for (c = 0; c < N && std::find(centres.begin(), centres.end(), c) != centres.end(); ++c) {
            }
        centres.push_back(c);
        for (int i = 0; i < N; ++i)
            dist(i) = std::min(dist(i), (X.col(i) - X.col(c)).squaredNorm());
    }
    const double share = D > 1 ? 0.1 / (D - 1) : 0.0;
    Eigen::MatrixXd v = Eigen::MatrixXd::Constant(D, N, share);
    for (int i = 0; i < N; ++i) {
        int best = 0;
        double bd = std::numeric_limits<double>::infinity();
        for (int d = 0; d < D; ++d) {
            double q = (X.col(i) - X.col(centres[d])).squaredNorm();
            if (q < bd - 1e-15) {
                bd = q;
                best = d;
            }
        }
        v(best, i) = D > 1 ? 0.9 : 1.0;
    }
    return v;
}

struct RunState {
    Eigen::MatrixXd theta, v, ll;
    double J = -INFINITY, grad_norm = 0.0;
    int iterations = 0;
};

} // namespace

Expected<double> memtirl_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                   const Eigen::MatrixXd &theta, const Eigen::MatrixXd &v,
                                   double lambda, double prior_sigma, Eigen::MatrixXd *grad_theta,
                                   Eigen::MatrixXd *grad_v)
{
    Expected<DemoSet> ds = make_demo_set(mdp, demos);
    if (!ds)
        return ds.status();
    if (theta.rows() != mdp.num_features || theta.cols() < 1 || !theta.allFinite())
        return Status::invalid("theta must be K x D with finite entries");
    Status st = check_v(v, (int)theta.cols(), ds->n);
    if (!st)
        return st;
    TrajectoryMaxEnt engine(mdp);
    const int D = static_cast<int>(theta.cols());
    const double n = ds->n;
    Eigen::MatrixXd ll(D, ds->n);
    if (grad_theta)
        grad_theta->resize(mdp.num_features, D);
    for (int d = 0; d < D; ++d) {
        if (!(st = engine.backward(theta.col(d), ds->max_steps)))
            return st;
        ll.row(d) = demo_log_likelihoods(engine, *ds).transpose();
        if (grad_theta) {
            Eigen::VectorXd w = v.row(d).transpose();
            grad_theta->col(d) = (ds->F * w - weighted_expected_features(engine, *ds, w) -
                                  prior_precision(prior_sigma) * theta.col(d)) / n;
        }
    }
    if (grad_v) {
        Eigen::VectorXd pi = v.rowwise().sum() / n;
        grad_v->resize(D, ds->n);
        for (int d = 0; d < D; ++d)
            grad_v->row(d) = (ll.row(d).array() + lambda * (std::log(pi(d)) + 1.0)) / n;
    }
    return objective_from(ll, v, theta, lambda, prior_sigma);
}

Expected<MemtirlOptions> memtirl_options_from(const MethodOptions &o)
{
    Status st = check_params(o, {"lambda", "prior_sigma", "v_step", "restarts", "theta_iterations",
                                 "prune_mass", "gradient_tolerance", "assignment_tolerance"});
    if (!st)
        return st;
    MemtirlOptions m;
    m.seed = o.seed;
    m.max_clusters = o.max_clusters;
    if (o.max_iterations > 0)
        m.max_outer_iterations = o.max_iterations;
    m.lambda = param_or(o, "lambda", m.lambda);
    m.prior_sigma = param_or(o, "prior_sigma", m.prior_sigma);
    m.v_step = param_or(o, "v_step", m.v_step);
    m.restarts = static_cast<int>(param_or(o, "restarts", m.restarts));
    m.theta_iterations = static_cast<int>(param_or(o, "theta_iterations", m.theta_iterations));
    m.prune_mass = param_or(o, "prune_mass", m.prune_mass);
    m.gradient_tolerance = param_or(o, "gradient_tolerance", m.gradient_tolerance);
    m.assignment_tolerance = param_or(o, "assignment_tolerance", m.assignment_tolerance);
    return m;
}

static Status check_options(const MemtirlOptions &o)
{
    if (o.max_clusters < 1 || o.max_clusters > 64)
        return Status::invalid("memtirl: max_clusters must be in 1..64");
    if (!(o.lambda >= 0.0) || !std::isfinite(o.lambda))
        return Status::invalid("memtirl: lambda must be a finite number >= 0");
    if (!(o.v_step > 0.0) || !std::isfinite(o.v_step))
        return Status::invalid("memtirl: v_step must be positive");
    if (o.restarts < 1 || o.max_outer_iterations < 1 || o.theta_iterations < 1)
        return Status::invalid("memtirl: restarts and iteration limits must be >= 1");
    if (!(o.prune_mass >= 0.0) || !(o.gradient_tolerance > 0.0) || !(o.assignment_tolerance > 0.0))
        return Status::invalid("memtirl: tolerances must be positive");
    if (!std::isfinite(o.prior_sigma))
        return Status::invalid("memtirl: prior_sigma must be finite");
    return Status::ok();
}

Expected<MultiTaskResult> memtirl_learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const MemtirlOptions &opt, const ProgressCallback &progress)
{
    auto t0 = std::chrono::steady_clock::now();
    Status st = check_options(opt);
    if (!st)
        return st;
    Expected<DemoSet> dsx = make_demo_set(mdp, demos);
    if (!dsx)
        return dsx.status();
    const DemoSet &ds = *dsx;
    const int N = ds.n, K = mdp.num_features;
    const double n = N;
    const double prec = prior_precision(opt.prior_sigma);
    TrajectoryMaxEnt engine(mdp);
    RunState best;
    bool cancelled = false;
    int total_iterations = 0;
    const int budget = opt.restarts * opt.max_outer_iterations;

    for (int restart = 0; restart < opt.restarts && !cancelled; ++restart) {
        om_rng_t rng;
        om_rng_seed(&rng, opt.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(restart));
        int D = std::min(opt.max_clusters, N);
        RunState run;
        run.v = initial_assignment(ds, D, &rng);
        run.theta = Eigen::MatrixXd::Zero(K, D);
        for (int it = 1; it <= opt.max_outer_iterations; ++it) {
            // theta-step: the v-weighted MaxEnt MAP problem of each cluster is
            // concave, so L-BFGS from the previous theta is cheap and exact.
            run.grad_norm = 0.0;
            for (int d = 0; d < D; ++d) {
                const Eigen::VectorXd w = run.v.row(d).transpose();
                LbfgsFunction f = [&](const Eigen::VectorXd &x, Eigen::VectorXd &g) -> double {
                    Status s = engine.backward(x, ds.max_steps);
                    if (!s) {
                        g.setZero(K);
                        return -INFINITY;
                    }
                    Eigen::VectorXd ll = demo_log_likelihoods(engine, ds);
                    g = (ds.F * w - weighted_expected_features(engine, ds, w) - prec * x) / n;
                    return (w.dot(ll) - 0.5 * prec * x.squaredNorm()) / n;
                };
                LbfgsOptions lo;
                lo.max_iterations = opt.theta_iterations;
                lo.gradient_tolerance = opt.gradient_tolerance;
                Eigen::VectorXd x = run.theta.col(d);
                LbfgsResult lr = lbfgs_maximize(f, x, lo);
                run.theta.col(d) = x;
                run.grad_norm = std::max(run.grad_norm, lr.gradient_norm);
            }
            if (!(st = all_log_likelihoods(engine, ds, run.theta, run.ll)))
                return st;
            // v-step: exponentiated gradient on each demo's simplex; the +1 of
            // dJ/dv is common to all clusters and cancels in the normalisation.
            Eigen::VectorXd pi = run.v.rowwise().sum() / n;
            Eigen::MatrixXd vn(D, N);
            for (int i = 0; i < N; ++i) {
                Eigen::VectorXd g(D);
                for (int d = 0; d < D; ++d)
                    g(d) = run.ll(d, i) + opt.lambda * std::log(std::max(pi(d), 1e-300));
                g.array() -= g.maxCoeff();
                Eigen::VectorXd col = run.v.col(i).array() * (opt.v_step * g.array()).exp();
                vn.col(i) = col / col.sum();
            }
            double change = (vn - run.v).cwiseAbs().maxCoeff();
            run.v = vn;
            // Prune clusters the entropy term has emptied.
            pi = run.v.rowwise().sum() / n;
            std::vector<int> keep;
            for (int d = 0; d < D; ++d)
                if (n * pi(d) >= opt.prune_mass)
                    keep.push_back(d);
            if (keep.empty()) { // cannot happen (masses sum to N), but stay total
                int dmax;
                pi.maxCoeff(&dmax);
                keep.push_back(dmax);
            }
            bool pruned = static_cast<int>(keep.size()) < D;
            if (pruned) {
                Eigen::MatrixXd th(K, keep.size()), vv(keep.size(), N), l2(keep.size(), N);
                for (size_t q = 0; q < keep.size(); ++q) {
                    th.col(q) = run.theta.col(keep[q]);
                    vv.row(q) = run.v.row(keep[q]);
                    l2.row(q) = run.ll.row(keep[q]);
                }
                D = static_cast<int>(keep.size());
                Eigen::VectorXd pk = vv.rowwise().sum() / n;
                for (int i = 0; i < N; ++i) {
                    double s = vv.col(i).sum();
                    if (s > 1e-12) {
                        vv.col(i) /= s;
                    } else { // all its mass was in pruned clusters: best remaining one
                        int b = 0;
                        double bv = -INFINITY;
                        for (int d = 0; d < D; ++d) {
                            double g = l2(d, i) + opt.lambda * std::log(std::max(pk(d), 1e-300));
                            if (g > bv) {
                                bv = g;
                                b = d;
                            }
                        }
                        vv.col(i).setZero();
                        vv(b, i) = 1.0;
                    }
                }
                run.theta = th;
                run.v = vv;
                run.ll = l2;
            }
            run.J = objective_from(run.ll, run.v, run.theta, opt.lambda, opt.prior_sigma);
            run.iterations = it;
            ++total_iterations;
            if (progress) {
                Progress p;
                p.iteration = total_iterations;
                p.objective = run.J;
                p.gradient_norm = run.grad_norm;
                p.clusters = D;
                p.progress = std::min(1.0, (restart * opt.max_outer_iterations + it) / (double)budget);
                if (!progress(p)) {
                    cancelled = true;
                    break;
                }
            }
            if (!pruned && change < opt.assignment_tolerance && run.grad_norm < opt.gradient_tolerance)
                break;
        }
        if (run.J > best.J)
            best = std::move(run);
    }
    if (cancelled)
        return Status::error(ErrorCode::kCancelled, "memtirl: cancelled");
    if (!std::isfinite(best.J))
        return Status::error(ErrorCode::kNumerical, "memtirl: objective is not finite");

    // Hard assignment; clusters that end with no demonstration are dropped.
    MultiTaskResult out;
    out.method = "memtirl";
    const int D = static_cast<int>(best.v.rows());
    std::vector<int> hard(N), remap(D, -1);
    for (int i = 0; i < N; ++i)
        best.v.col(i).maxCoeff(&hard[i]);
    for (int i = 0; i < N; ++i)
        if (remap[hard[i]] < 0) {
            remap[hard[i]] = static_cast<int>(out.behaviours.size());
            out.behaviours.emplace_back();
            out.behaviours.back().theta = best.theta.col(hard[i]);
        }
    for (int i = 0; i < N; ++i)
        out.assignment.push_back(remap[hard[i]]);
    out.iterations = total_iterations;
    out.objective = best.J;
    out.gradient_norm = best.grad_norm;
    if (!(st = finish_result(mdp, out)))
        return st;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

namespace {

class MemtirlMethod final : public Method {
public:
    std::string name() const override { return "memtirl"; }
    std::string description() const override
    {
        return "ME-MTIRL (number of behaviours learned, up to max_clusters); params: lambda, "
               "prior_sigma, v_step, restarts, theta_iterations, prune_mass, gradient_tolerance, "
               "assignment_tolerance";
    }
    Expected<MultiTaskResult> learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                    const MethodOptions &options,
                                    const ProgressCallback &progress) const override
    {
        Expected<MemtirlOptions> mo = memtirl_options_from(options);
        if (!mo)
            return mo.status();
        return memtirl_learn(mdp, demos, *mo, progress);
    }
};

} // namespace

std::unique_ptr<Method> make_memtirl_method() { return std::make_unique<MemtirlMethod>(); }

} // namespace memtirl::learner
