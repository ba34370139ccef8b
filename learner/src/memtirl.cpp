// ME-MTIRL: block-coordinate ascent on J(theta, v) (docs/memtirl.md).
#include "memtirl/learner/memtirl.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "demo_set.hpp"
#include "likelihood.hpp"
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
    Eigen::MatrixXd fitted_v;    ///< v each cluster's theta was last fitted to
    std::vector<char> converged; ///< that fit met the gradient tolerance
    double J = -std::numeric_limits<double>::infinity(), grad_norm = 0.0;
    int iterations = 0;
};

// Block-coordinate ascent on J for one restart (docs/memtirl.md).
class Ascent {
public:
    Ascent(const MemtirlOptions &opt, Likelihood &lik, int n, int k, const ProgressCallback &progress,
           int *total_iterations, int budget, int restart)
        : opt_(opt), lik_(lik), N_(n), K_(k), n_(n), prec_(prior_precision(opt.prior_sigma)),
          progress_(progress), total_(total_iterations), budget_(budget), restart_(restart)
    {
    }

    bool cancelled() const { return cancelled_; }
    Status status() const { return status_; }

    // theta-step: each cluster's v-weighted MAP problem is concave, so L-BFGS
    // from the previous theta is cheap; a cluster whose weights did not move
    // since a converged fit is already optimal and is skipped.
    bool fit_thetas(RunState &run)
    {
        const int D = static_cast<int>(run.theta.cols());
        if (run.fitted_v.rows() != D || run.fitted_v.cols() != N_) {
            run.fitted_v = Eigen::MatrixXd::Constant(D, N_, -1.0);
            run.converged.assign(D, 0);
        }
        run.ll.conservativeResize(D, N_);
        run.grad_norm = 0.0;
        for (int d = 0; d < D; ++d) {
            if (run.converged[d] &&
                (run.v.row(d) - run.fitted_v.row(d)).cwiseAbs().maxCoeff() < 1e-12)
                continue;
            const Eigen::VectorXd w = run.v.row(d).transpose();
            Eigen::VectorXd last_x, last_ll;
            LbfgsFunction f = [&](const Eigen::VectorXd &x, Eigen::VectorXd &g) -> double {
                Status s = lik_.evaluate(x);
                if (!s) {
                    g.setZero(K_);
                    return -std::numeric_limits<double>::infinity();
                }
                last_x = x;
                last_ll = lik_.log_likelihoods();
                g = (lik_.gradient(w) - prec_ * x) / n_;
                return (w.dot(last_ll) - 0.5 * prec_ * x.squaredNorm()) / n_;
            };
            LbfgsOptions lo;
            lo.max_iterations = opt_.theta_iterations;
            lo.gradient_tolerance = opt_.gradient_tolerance;
            Eigen::VectorXd x = run.theta.col(d);
            LbfgsResult lr = lbfgs_maximize(f, x, lo);
            run.theta.col(d) = x;
            if (last_x.size() != x.size() || last_x != x) {
                if (!(status_ = lik_.evaluate(x)))
                    return false;
                last_ll = lik_.log_likelihoods();
            }
            run.ll.row(d) = last_ll.transpose();
            run.fitted_v.row(d) = run.v.row(d);
            run.converged[d] = lr.gradient_norm < opt_.gradient_tolerance;
            run.grad_norm = std::max(run.grad_norm, lr.gradient_norm);
        }
        return true;
    }

    // Keeps clusters d in keep (in order); columns of v are renormalised and a
    // demo left with no mass goes to its best remaining cluster.
    void restrict(RunState &run, const std::vector<int> &keep) const
    {
        const int D = static_cast<int>(keep.size());
        Eigen::MatrixXd th(K_, D), vv(D, N_), l2(D, N_), fv(D, N_);
        std::vector<char> conv(D);
        for (int q = 0; q < D; ++q) {
            th.col(q) = run.theta.col(keep[q]);
            vv.row(q) = run.v.row(keep[q]);
            l2.row(q) = run.ll.row(keep[q]);
            fv.row(q) = run.fitted_v.row(keep[q]);
            conv[q] = run.converged[keep[q]];
        }
        Eigen::VectorXd pk = vv.rowwise().sum() / n_;
        for (int i = 0; i < N_; ++i) {
            double sum = vv.col(i).sum();
            if (sum > 1e-12) {
                vv.col(i) /= sum;
                continue;
            }
            int best = 0;
            double bv = -std::numeric_limits<double>::infinity();
            for (int d = 0; d < D; ++d) {
                double g = l2(d, i) + opt_.lambda * std::log(std::max(pk(d), 1e-300));
                if (g > bv) {
                    bv = g;
                    best = d;
                }
            }
            vv.col(i).setZero();
            vv(best, i) = 1.0;
        }
        run.theta = th;
        run.v = vv;
        run.ll = l2;
        run.fitted_v = fv;
        run.converged = conv;
    }

    // Alternates theta- and v-steps until v and theta are stationary.
    bool converge(RunState &run)
    {
        std::vector<int> hard_prev;
        double J_prev = -std::numeric_limits<double>::infinity();
        for (int it = 1; it <= opt_.max_outer_iterations; ++it) {
            if (!fit_thetas(run))
                return false;
            int D = static_cast<int>(run.theta.cols());
            // v-step: exponentiated gradient on each demo's simplex; the +1
            // of dJ/dv is common to all clusters and cancels.
            Eigen::VectorXd pi = run.v.rowwise().sum() / n_;
            Eigen::MatrixXd vn(D, N_);
            for (int i = 0; i < N_; ++i) {
                Eigen::VectorXd g(D);
                for (int d = 0; d < D; ++d)
                    g(d) = run.ll(d, i) + opt_.lambda * std::log(std::max(pi(d), 1e-300));
                g.array() -= g.maxCoeff();
                Eigen::VectorXd col = run.v.col(i).array() * (opt_.v_step * g.array()).exp();
                vn.col(i) = col / col.sum();
            }
            double change = (vn - run.v).cwiseAbs().maxCoeff();
            run.v = vn;
            // Prune the clusters the entropy term has emptied.
            pi = run.v.rowwise().sum() / n_;
            std::vector<int> keep;
            for (int d = 0; d < D; ++d)
                if (n_ * pi(d) >= opt_.prune_mass)
                    keep.push_back(d);
            if (keep.empty()) { // masses sum to N, so only with prune_mass > N / D
                int dmax;
                pi.maxCoeff(&dmax);
                keep.push_back(dmax);
            }
            bool pruned = static_cast<int>(keep.size()) < D;
            if (pruned)
                restrict(run, keep);
            run.J = objective_from(run.ll, run.v, run.theta, opt_.lambda, opt_.prior_sigma);
            run.iterations = it;
            ++*total_;
            if (!report(run))
                return false;
            std::vector<int> hard(N_);
            for (int i = 0; i < N_; ++i)
                run.v.col(i).maxCoeff(&hard[i]);
            // Stationary: v no longer moves, or J stopped rising with the hard
            // assignment fixed (a cluster still draining slowly is left to
            // the removal moves, which are much cheaper than waiting).
            bool stalled = !pruned && hard == hard_prev &&
                           run.J - J_prev <= opt_.objective_tolerance * std::max(1.0, std::fabs(run.J));
            if (run.grad_norm < opt_.gradient_tolerance && !pruned &&
                (change < opt_.assignment_tolerance || stalled))
                break;
            hard_prev = std::move(hard);
            J_prev = run.J;
        }
        return true;
    }

    // Cluster-removal moves: the v-step is a local ascent and cannot leave a
    // symmetric state (two clusters sharing one behaviour with equal mass).
    // Screen every single-cluster deletion by one theta-step (only the
    // clusters that receive its demonstrations are refitted), converge the
    // most promising one, and keep it if J rose; repeat.
    bool improve_by_removal(RunState &run)
    {
        while (run.theta.cols() > 1) {
            const int D = static_cast<int>(run.theta.cols());
            RunState best;
            for (int drop = 0; drop < D; ++drop) {
                RunState cand = run;
                std::vector<int> keep;
                for (int d = 0; d < D; ++d)
                    if (d != drop)
                        keep.push_back(d);
                restrict(cand, keep);
                if (!fit_thetas(cand))
                    return false;
                cand.J = objective_from(cand.ll, cand.v, cand.theta, opt_.lambda, opt_.prior_sigma);
                if (cand.J > best.J)
                    best = std::move(cand);
            }
            if (!converge(best))
                return false;
            if (!(best.J > run.J + 1e-12 * std::max(1.0, std::fabs(run.J))))
                break;
            run = std::move(best);
        }
        return true;
    }

private:
    bool report(const RunState &run)
    {
        if (!progress_)
            return true;
        Progress p;
        p.iteration = *total_;
        p.objective = run.J;
        p.gradient_norm = run.grad_norm;
        p.clusters = static_cast<int>(run.theta.cols());
        p.progress = std::min(0.99, (restart_ + std::min(1.0, run.iterations / 50.0)) / budget_);
        if (!progress_(p)) {
            cancelled_ = true;
            status_ = Status::error(ErrorCode::kCancelled, "memtirl: cancelled");
            return false;
        }
        return true;
    }

    const MemtirlOptions &opt_;
    Likelihood &lik_;
    int N_, K_;
    double n_, prec_;
    const ProgressCallback &progress_;
    int *total_;
    int budget_, restart_;
    bool cancelled_ = false;
    Status status_;
};

} // namespace

Expected<double> memtirl_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                   const Eigen::MatrixXd &theta, const Eigen::MatrixXd &v,
                                   const MemtirlOptions &options, Eigen::MatrixXd *grad_theta,
                                   Eigen::MatrixXd *grad_v)
{
    std::unique_ptr<Likelihood> lik = make_likelihood(mdp, options.likelihood);
    Status st = lik->prepare(demos);
    if (!st)
        return st;
    if (theta.rows() != mdp.num_features || theta.cols() < 1 || !theta.allFinite())
        return Status::invalid("theta must be K x D with finite entries");
    const int N = static_cast<int>(demos.size());
    if (!(st = check_v(v, (int)theta.cols(), N)))
        return st;
    const int D = static_cast<int>(theta.cols());
    const double n = N;
    const double prec = prior_precision(options.prior_sigma);
    Eigen::MatrixXd ll(D, N);
    if (grad_theta)
        grad_theta->resize(mdp.num_features, D);
    for (int d = 0; d < D; ++d) {
        if (!(st = lik->evaluate(theta.col(d))))
            return st;
        ll.row(d) = lik->log_likelihoods().transpose();
        if (grad_theta)
            grad_theta->col(d) = (lik->gradient(v.row(d).transpose()) - prec * theta.col(d)) / n;
    }
    if (grad_v) {
        Eigen::VectorXd pi = v.rowwise().sum() / n;
        grad_v->resize(D, N);
        for (int d = 0; d < D; ++d)
            grad_v->row(d) = (ll.row(d).array() + options.lambda * (std::log(pi(d)) + 1.0)) / n;
    }
    return objective_from(ll, v, theta, options.lambda, options.prior_sigma);
}

Expected<MemtirlOptions> memtirl_options_from(const MethodOptions &o)
{
    Status st = check_params(o, {"lambda", "prior_sigma", "v_step", "restarts", "theta_iterations",
                                 "prune_mass", "gradient_tolerance", "assignment_tolerance",
                                 "objective_tolerance", "likelihood"});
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
    m.objective_tolerance = param_or(o, "objective_tolerance", m.objective_tolerance);
    double lk = param_or(o, "likelihood", 0.0);
    if (lk != 0.0 && lk != 1.0)
        return Status::invalid("memtirl: likelihood must be 0 (causal) or 1 (trajectory)");
    m.likelihood = lk == 1.0 ? LikelihoodModel::kTrajectory : LikelihoodModel::kCausal;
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
    if (!(o.prune_mass >= 0.0) || !(o.gradient_tolerance > 0.0) || !(o.assignment_tolerance > 0.0) ||
        !(o.objective_tolerance >= 0.0))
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
    std::unique_ptr<Likelihood> lik = make_likelihood(mdp, opt.likelihood);
    if (!(st = lik->prepare(demos)))
        return st;
    RunState best;
    int total_iterations = 0;
    for (int restart = 0; restart < opt.restarts; ++restart) {
        om_rng_t rng;
        om_rng_seed(&rng, opt.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(restart));
        const int D = std::min(opt.max_clusters, N);
        RunState run;
        run.v = initial_assignment(ds, D, &rng);
        run.theta = Eigen::MatrixXd::Zero(K, D);
        Ascent ascent(opt, *lik, N, K, progress, &total_iterations, opt.restarts, restart);
        if (!ascent.converge(run) || !ascent.improve_by_removal(run))
            return ascent.status();
        if (run.J > best.J)
            best = std::move(run);
    }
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
               "assignment_tolerance, objective_tolerance, likelihood (0 causal, 1 trajectory)";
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
