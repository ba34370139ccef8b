// Single-task MaxEnt IRL on the trajectory-level distribution, by L-BFGS.
#include "memtirl/learner/maxent.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "demo_set.hpp"
#include "memtirl/learner/lbfgs.hpp"
#include "method_factories.hpp"

namespace memtirl::learner {

Expected<DemoSet> make_demo_set(const TabularMdp &mdp, const std::vector<Trajectory> &demos)
{
    Status st = validate_trajectories(mdp, demos);
    if (!st)
        return st;
    DemoSet ds;
    ds.n = static_cast<int>(demos.size());
    ds.F.resize(mdp.num_features, ds.n);
    std::set<int> lens;
    for (int i = 0; i < ds.n; ++i) {
        Expected<Eigen::VectorXd> f = feature_counts(mdp, demos[i]);
        if (!f)
            return f.status();
        ds.F.col(i) = *f;
        ds.s0.push_back(demos[i].states[0]);
        ds.steps.push_back(demos[i].steps());
        lens.insert(demos[i].steps());
    }
    ds.lengths.assign(lens.begin(), lens.end());
    for (int i = 0; i < ds.n; ++i)
        ds.length_of.push_back(static_cast<int>(
            std::lower_bound(ds.lengths.begin(), ds.lengths.end(), ds.steps[i]) -
            ds.lengths.begin()));
    ds.max_steps = ds.lengths.back();
    return ds;
}

Eigen::VectorXd weighted_expected_features(TrajectoryMaxEnt &engine, const DemoSet &ds,
                                           const Eigen::VectorXd &weight)
{
    const TabularMdp &mdp = engine.mdp();
    Eigen::VectorXd total = Eigen::VectorXd::Zero(mdp.num_features);
    Eigen::VectorXd w(mdp.num_states);
    for (size_t L = 0; L < ds.lengths.size(); ++L) {
        w.setZero();
        bool any = false;
        for (int i = 0; i < ds.n; ++i)
            if (ds.length_of[i] == (int)L && weight(i) != 0.0) {
                w(ds.s0[i]) += weight(i);
                any = true;
            }
        if (any)
            total += engine.expected_features(w, ds.lengths[L]);
    }
    return total;
}

Eigen::VectorXd demo_log_likelihoods(const TrajectoryMaxEnt &engine, const DemoSet &ds)
{
    Eigen::VectorXd ll(ds.n);
    for (int i = 0; i < ds.n; ++i)
        ll(i) = engine.log_likelihood(ds.F.col(i), ds.s0[i], ds.steps[i]);
    return ll;
}

namespace {

// Mean log-likelihood minus the prior, and its gradient, for demo weights wt.
double weighted_objective(TrajectoryMaxEnt &engine, const DemoSet &ds, const Eigen::VectorXd &wt,
                          const Eigen::VectorXd &theta, double prior_sigma, double n_norm,
                          Eigen::VectorXd *grad, Status *st)
{
    Status s = engine.backward(theta, ds.max_steps);
    if (!s) {
        if (st)
            *st = s;
        return -INFINITY;
    }
    Eigen::VectorXd ll = demo_log_likelihoods(engine, ds);
    double prior = prior_sigma > 0.0 ? 1.0 / (prior_sigma * prior_sigma) : 0.0;
    double J = (wt.dot(ll) - 0.5 * prior * theta.squaredNorm()) / n_norm;
    if (grad)
        *grad = (ds.F * wt - weighted_expected_features(engine, ds, wt) - prior * theta) / n_norm;
    return J;
}

} // namespace

Expected<double> maxent_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                  const Eigen::VectorXd &theta, double prior_sigma,
                                  Eigen::VectorXd *gradient)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    Expected<DemoSet> ds = make_demo_set(mdp, demos);
    if (!ds)
        return ds.status();
    TrajectoryMaxEnt engine(mdp);
    double J = weighted_objective(engine, *ds, Eigen::VectorXd::Ones(ds->n), theta, prior_sigma,
                                  ds->n, gradient, &st);
    if (!st)
        return st;
    return J;
}

Expected<MaxEntResult> maxent_irl(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                  const MaxEntOptions &options, const ProgressCallback &progress)
{
    auto t0 = std::chrono::steady_clock::now();
    if (options.max_iterations <= 0 || !(options.gradient_tolerance > 0.0))
        return Status::invalid("maxent: max_iterations and gradient_tolerance must be positive");
    Expected<DemoSet> ds = make_demo_set(mdp, demos);
    if (!ds)
        return ds.status();
    TrajectoryMaxEnt engine(mdp);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(ds->n);
    Status failure;
    bool cancelled = false;
    int evals = 0;
    LbfgsFunction f = [&](const Eigen::VectorXd &x, Eigen::VectorXd &g) -> double {
        if (cancelled) {
            g.setZero(x.size());
            return -INFINITY;
        }
        Status st;
        double J = weighted_objective(engine, *ds, ones, x, options.prior_sigma, ds->n, &g, &st);
        if (!st) {
            g.setZero(x.size());
            return -INFINITY; // the line search shortens the step
        }
        ++evals;
        if (progress) {
            Progress p;
            p.iteration = evals;
            p.objective = J;
            p.gradient_norm = g.lpNorm<Eigen::Infinity>();
            p.clusters = 1;
            p.progress = std::min(1.0, evals / (double)options.max_iterations);
            if (!progress(p))
                cancelled = true;
        }
        return J;
    };
    MaxEntResult res;
    res.theta = Eigen::VectorXd::Zero(mdp.num_features);
    LbfgsOptions lo;
    lo.max_iterations = options.max_iterations;
    lo.gradient_tolerance = options.gradient_tolerance;
    LbfgsResult lr = lbfgs_maximize(f, res.theta, lo);
    if (cancelled)
        return Status::error(ErrorCode::kCancelled, "maxent: cancelled");
    if (!std::isfinite(lr.value))
        return Status::error(ErrorCode::kNumerical, "maxent: objective is not finite");
    res.iterations = lr.iterations;
    res.objective = lr.value;
    res.gradient_norm = lr.gradient_norm;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    (void)failure;
    return res;
}

namespace {

class MaxEntMethod final : public Method {
public:
    std::string name() const override { return "maxent"; }
    std::string description() const override
    {
        return "single-task MaxEnt IRL (one behaviour for all demonstrations); params: "
               "prior_sigma, gradient_tolerance";
    }
    Expected<MultiTaskResult> learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                    const MethodOptions &options,
                                    const ProgressCallback &progress) const override
    {
        Status st = check_params(options, {"prior_sigma", "gradient_tolerance"});
        if (!st)
            return st;
        MaxEntOptions mo;
        mo.prior_sigma = param_or(options, "prior_sigma", mo.prior_sigma);
        mo.gradient_tolerance = param_or(options, "gradient_tolerance", mo.gradient_tolerance);
        if (options.max_iterations > 0)
            mo.max_iterations = options.max_iterations;
        Expected<MaxEntResult> r = maxent_irl(mdp, demos, mo, progress);
        if (!r)
            return r.status();
        MultiTaskResult out;
        out.method = name();
        out.behaviours.resize(1);
        out.behaviours[0].theta = r->theta;
        out.assignment.assign(demos.size(), 0);
        out.iterations = r->iterations;
        out.objective = r->objective;
        out.gradient_norm = r->gradient_norm;
        if (!(st = finish_result(mdp, out)))
            return st;
        out.seconds = r->seconds;
        return out;
    }
};

} // namespace

std::unique_ptr<Method> make_maxent_method() { return std::make_unique<MaxEntMethod>(); }

} // namespace memtirl::learner
