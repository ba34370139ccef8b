// ME-MTIRL: block-coordinate ascent on J(theta, v) (docs/memtirl.md).
#include "memtirl/learner/memtirl.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "demo_set.hpp"
#include "likelihood.hpp"
#include "memtirl_model.hpp"
#include "memtirl/learner/lbfgs.hpp"
#include "memtirl_internal.hpp"
#include "method_factories.hpp"

extern "C" {
#include "memtirl/trajectory.h"
}

namespace memtirl::learner {

using namespace memtirl_detail;

namespace {

// What J adds to the likelihood (docs/memtirl.md, sections 3 and 10).
struct Criterion {
    double lambda = 1.0;
    bool evidence = false; ///< select the number of clusters by the Laplace evidence
};

// lambda * sum_d pi_d log pi_d, with 0 log 0 = 0.
double entropy_term(const Eigen::VectorXd &pi, double lambda)
{
    double e = 0.0;
    for (int d = 0; d < pi.size(); ++d)
        if (pi(d) > 0.0)
            e += pi(d) * std::log(pi(d));
    return lambda * e;
}

// J = (1/N) [sum v ll + sum_d log prior(x_d)] + lambda sum pi log pi.
double objective_from(const Eigen::MatrixXd &ll, const Eigen::MatrixXd &v, const Eigen::MatrixXd &x,
                      const ClusterModel &model, const Criterion &c)
{
    const double n = static_cast<double>(v.cols());
    Eigen::VectorXd pi = v.rowwise().sum() / n;
    double J = v.cwiseProduct(ll).sum();
    for (int d = 0; d < x.cols(); ++d)
        J += model.log_prior(x.col(d));
    return J / n + entropy_term(pi, c.lambda);
}

// N dJ/dv_{d,i} without the common lambda (the +1 of d(pi log pi)/dv).
double v_gradient(const Eigen::MatrixXd &ll, const Eigen::VectorXd &pi, int d, int i, const Criterion &c)
{
    return ll(d, i) + c.lambda * std::log(std::max(pi(d), 1e-300));
}

Criterion criterion_of(const MemtirlOptions &o)
{
    Criterion c;
    c.lambda = o.lambda;
    c.evidence = o.selection == MemtirlSelection::kEvidence;
    return c;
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
    /** What restarts and removal moves compare: J, or with the evidence rule
     *  the log posterior of the clustering under the Dirichlet-process mixture,
     *  per demonstration, with each cluster's weights integrated out by Laplace
     *  (docs/memtirl.md, section 10). */
    double score = -std::numeric_limits<double>::infinity();
    int iterations = 0;
    /** Occam factor per cluster and the (x, v) it was computed at: the
     *  removal moves re-score many states in which most clusters are unchanged. */
    std::vector<double> occam;
    Eigen::MatrixXd occam_x, occam_v;
};

// Block-coordinate ascent on J for one restart (docs/memtirl.md).
class Ascent {
public:
    Ascent(const MemtirlOptions &opt, ClusterModel &model, int n, const ProgressCallback &progress,
           int *total_iterations, int budget, int restart)
        : opt_(opt), lik_(model), crit_(criterion_of(opt)), N_(n), K_(model.dim()), n_(n),
          progress_(progress), total_(total_iterations), budget_(budget), restart_(restart)
    {
    }

    double objective(const RunState &run) const { return objective_from(run.ll, run.v, run.theta, lik_, crit_); }

    bool update_score(RunState &run)
    {
        run.score = run.J;
        if (!crit_.evidence)
            return true;
        const int D = static_cast<int>(run.theta.cols());
        const Eigen::VectorXd sd = lik_.prior_sd();
        if ((int)run.occam.size() != D || run.occam_x.cols() != D || run.occam_v.rows() != D) {
            run.occam.assign(D, 0.0);
            run.occam_x = Eigen::MatrixXd::Constant(run.theta.rows(), D, std::nan(""));
            run.occam_v = Eigen::MatrixXd::Constant(D, N_, -1.0);
        }
        double occ = partition_terms(run);
        for (int d = 0; d < D; ++d) {
            if (!(run.occam_x.col(d) == run.theta.col(d) && run.occam_v.row(d) == run.v.row(d))) {
                Expected<double> o = occam_factor(lik_, run.theta.col(d), run.v.row(d).transpose(), sd);
                if (!o) {
                    status_ = o.status();
                    return false;
                }
                run.occam[d] = *o;
                run.occam_x.col(d) = run.theta.col(d);
                run.occam_v.row(d) = run.v.row(d);
            }
            occ += run.occam[d];
        }
        run.score += occ / n_;
        return true;
    }

    // The evidence score without the clusters' Occam factors: each is
    // -(1/2) log det(I + S H S) clamped at <= 0, so this is an upper bound of
    // the score at the same (theta, v).
    double partition_terms(const RunState &run) const
    {
        // The continuous part's plug-in assignment term (lambda sum pi log pi)
        // is replaced by the Dirichlet-process (Chinese restaurant) probability
        // of the partition, with the masses n_d = N pi_d as counts.
        const int D = static_cast<int>(run.theta.cols());
        Eigen::VectorXd pi = run.v.rowwise().sum() / n_;
        double occ = -n_ * entropy_term(pi, crit_.lambda) + D * std::log(opt_.alpha) + std::lgamma(opt_.alpha) -
                     std::lgamma(n_ + opt_.alpha);
        if (opt_.marginal)
            occ += assignment_gain(run.ll, run.v, pi);
        for (int d = 0; d < D; ++d)
            occ += std::lgamma(std::max(n_ * pi(d), 1e-300));
        return occ;
    }

    /** Warm updates (MemtirlSession::refine): before the chosen deletion is
     *  converged, one outer iteration with at most @p theta_iterations L-BFGS
     *  iterations per cluster screens it (0 = converge it at once, as a cold
     *  run does). */
    void set_removal_screen(int theta_iterations) { removal_screen_ = theta_iterations; }

    // update_score, unless the score is at most @p bar: the Occam factors
    // are each <= 0, so from the score without them (an upper bound) they
    // are added largest cluster first (the most negative, usually) and the
    // rest is skipped once the bound is at most bar; then run.score is that
    // bound and *below is set. A warm update's split candidates are compared
    // this way (most lose; the factors are 2P gradient passes per cluster).
    bool update_score_unless_below(RunState &run, double bar, bool *below)
    {
        *below = false;
        if (!crit_.evidence || !std::isfinite(bar))
            return update_score(run);
        const int D = static_cast<int>(run.theta.cols());
        const double part = partition_terms(run);
        std::vector<int> order(D);
        std::iota(order.begin(), order.end(), 0);
        const Eigen::VectorXd mass = run.v.rowwise().sum();
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return mass(a) > mass(b); });
        const Eigen::VectorXd sd = lik_.prior_sd();
        double occ = 0.0;
        for (int d : order) {
            if (run.J + (part + occ) / n_ <= bar)
                break;
            Expected<double> o = occam_factor(lik_, run.theta.col(d), run.v.row(d).transpose(), sd);
            if (!o) {
                status_ = o.status();
                return false;
            }
            occ += *o;
        }
        run.score = run.J + (part + occ) / n_;
        *below = run.score <= bar;
        return true;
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
                g = (lik_.gradient(w) + lik_.grad_log_prior(x)) / n_;
                return (w.dot(last_ll) + lik_.log_prior(x)) / n_;
            };
            LbfgsOptions lo;
            lo.max_iterations = theta_cap_ > 0 ? std::min(theta_cap_, opt_.theta_iterations) : opt_.theta_iterations;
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
                double g = v_gradient(l2, pk, d, i, crit_);
                if (g > bv) {
                    bv = g;
                    best = d;
                }
            }
            vv.col(i).setZero();
            vv(best, i) = 1.0;
        }
        if ((int)run.occam.size() == (int)run.theta.cols() && run.occam_x.cols() == run.theta.cols()) {
            std::vector<double> oc(D);
            Eigen::MatrixXd ox(run.occam_x.rows(), D), ov(D, N_);
            for (int q = 0; q < D; ++q) {
                oc[q] = run.occam[keep[q]];
                ox.col(q) = run.occam_x.col(keep[q]);
                ov.row(q) = run.occam_v.row(keep[q]);
            }
            run.occam = std::move(oc);
            run.occam_x = ox;
            run.occam_v = ov;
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
        const int max_outer = outer_cap_ > 0 ? std::min(outer_cap_, opt_.max_outer_iterations) : opt_.max_outer_iterations;
        for (int it = 1; it <= max_outer; ++it) {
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
                    g(d) = v_gradient(run.ll, pi, d, i, crit_);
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
            run.J = objective(run);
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
        if (!update_score(run))
            return false;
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
                // Screened by J: the candidates differ mainly in likelihood, and
                // the Occam factors (2P gradient passes per cluster) are then
                // needed only for the state the best deletion converges to.
                // The evidence rule screens at the current weights (no refit):
                // J there is a lower bound of the refitted J, the ll of every
                // cluster for every demonstration is already known, and the
                // screens were a third of its likelihood evaluations
                // (docs/memtirl.md 11.3b); the chosen deletion is converged.
                if (!crit_.evidence && !fit_thetas(cand))
                    return false;
                cand.J = objective(cand);
                if (cand.J > best.J)
                    best = std::move(cand);
            }
            bool hopeless = false;
            if (removal_screen_ > 0 && !screen_deletion(best, run.score, &hopeless))
                return false;
            if (hopeless)
                break;
            if (!converge(best) || !update_score(best))
                return false;
            if (!(best.score > run.score + 1e-12 * std::max(1.0, std::fabs(run.score))))
                break;
            run = std::move(best);
        }
        return true;
    }

private:
    // A deletion that merges two behaviours loses far more likelihood than
    // the rest of its convergence can win back, and that convergence (one
    // cluster's weights fitted to another's demonstrations, from far away)
    // was about half of a warm update. So it is first climbed by two short
    // screens (one outer iteration, removal_screen_ L-BFGS iterations per
    // cluster, each), and given up when even an optimistic score stays below
    // @p bar: the score without its Occam factors (each <= 0) plus ten times
    // what the second screen still gained (the tail of a converging climb
    // shrinks). A heuristic bound, not a proof: the price of a deletion
    // wrongly given up is one update's clustering, and the next update with
    // the moves tries again (docs/learner-daemon.md, "Bounded work").
    bool screen_deletion(RunState &cand, double bar, bool *hopeless)
    {
        double J1 = cand.J;
        theta_cap_ = removal_screen_;
        outer_cap_ = 1;
        bool ok = converge(cand);
        if (ok) {
            J1 = cand.J;
            ok = converge(cand);
        }
        theta_cap_ = outer_cap_ = 0;
        if (!ok)
            return false;
        const double optimistic = cand.J + partition_terms(cand) / n_ + 10.0 * std::max(0.0, cand.J - J1);
        *hopeless = crit_.evidence && optimistic < bar;
        return true;
    }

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
    ClusterModel &lik_;
    Criterion crit_;
    int N_, K_;
    double n_;
    const ProgressCallback &progress_;
    int *total_;
    int budget_, restart_;
    bool cancelled_ = false;
    Status status_;
    int removal_screen_ = 0;
    int theta_cap_ = 0, outer_cap_ = 0; ///< > 0: limits of the current screen
};

} // namespace

Expected<double> memtirl_objective(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                   const Eigen::MatrixXd &theta, const Eigen::MatrixXd &v,
                                   const MemtirlOptions &options, Eigen::MatrixXd *grad_theta,
                                   Eigen::MatrixXd *grad_v)
{
    ClusterModel model(mdp, options);
    Status st = model.prepare(demos);
    if (!st)
        return st;
    const int K = mdp.num_features, P = model.dim();
    const bool with_eta = theta.rows() == P && P > K;
    if ((theta.rows() != K && !with_eta) || theta.cols() < 1 || !theta.allFinite())
        return Status::invalid(P > K ? "theta must be K x D or (K+1) x D with finite entries"
                                     : "theta must be K x D with finite entries");
    const int N = static_cast<int>(demos.size());
    if (!(st = check_v(v, (int)theta.cols(), N)))
        return st;
    const int D = static_cast<int>(theta.cols());
    const double n = N;
    Eigen::MatrixXd x(P, D);
    x.topRows(K) = theta.topRows(K);
    if (P > K)
        x.row(K) = with_eta ? Eigen::RowVectorXd(theta.row(K))
                            : Eigen::RowVectorXd::Constant(D, model.noise_prior_mean());
    Eigen::MatrixXd ll(D, N);
    if (grad_theta)
        grad_theta->resize(theta.rows(), D);
    for (int d = 0; d < D; ++d) {
        if (!(st = model.evaluate(x.col(d))))
            return st;
        ll.row(d) = model.log_likelihoods().transpose();
        if (grad_theta) {
            Eigen::VectorXd g = (model.gradient(v.row(d).transpose()) + model.grad_log_prior(x.col(d))) / n;
            grad_theta->col(d) = g.head(theta.rows());
        }
    }
    const Criterion crit = criterion_of(options);
    if (grad_v) {
        Eigen::VectorXd pi = v.rowwise().sum() / n;
        grad_v->resize(D, N);
        for (int d = 0; d < D; ++d)
            for (int i = 0; i < N; ++i)
                (*grad_v)(d, i) = (v_gradient(ll, pi, d, i, crit) + options.lambda) / n;
    }
    return objective_from(ll, v, x, model, crit);
}

Expected<MemtirlOptions> memtirl_options_from(const MethodOptions &o)
{
    Status st = check_params(o, {"lambda", "prior_sigma", "v_step", "restarts", "theta_iterations",
                                 "prune_mass", "gradient_tolerance", "assignment_tolerance",
                                 "objective_tolerance", "likelihood", "selection", "noise",
                                 "noise_prior_mean", "noise_prior_sigma", "alpha", "marginal"});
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
    double sel = param_or(o, "selection", 1.0);
    if (sel != 0.0 && sel != 1.0)
        return Status::invalid("memtirl: selection must be 0 (lambda) or 1 (evidence)");
    m.selection = sel == 0.0 ? MemtirlSelection::kLambda : MemtirlSelection::kEvidence;
    // The trajectory-level model has no per-step policy to mix noise into.
    double nz = param_or(o, "noise", m.likelihood == LikelihoodModel::kCausal ? 1.0 : 0.0);
    if (nz != 0.0 && nz != 1.0)
        return Status::invalid("memtirl: noise must be 0 or 1");
    if (nz == 1.0 && m.likelihood != LikelihoodModel::kCausal)
        return Status::invalid("memtirl: noise=1 needs the causal likelihood (likelihood=0)");
    m.noise = nz == 1.0;
    m.noise_prior_mean = param_or(o, "noise_prior_mean", m.noise_prior_mean);
    m.noise_prior_sigma = param_or(o, "noise_prior_sigma", m.noise_prior_sigma);
    m.alpha = param_or(o, "alpha", m.alpha);
    double mg = param_or(o, "marginal", 1.0);
    if (mg != 0.0 && mg != 1.0)
        return Status::invalid("memtirl: marginal must be 0 (classification score) or 1 (assignments integrated out)");
    m.marginal = mg == 1.0;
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
    if (!std::isfinite(o.noise_prior_mean) || !(o.noise_prior_sigma > 0.0) || !std::isfinite(o.noise_prior_sigma))
        return Status::invalid("memtirl: noise_prior_mean must be finite and noise_prior_sigma positive");
    if (!(o.alpha > 0.0) || !std::isfinite(o.alpha))
        return Status::invalid("memtirl: alpha must be a finite number > 0");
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
    ClusterModel model(mdp, opt);
    if (!(st = model.prepare(demos)))
        return st;
    RunState best;
    int total_iterations = 0;
    for (int restart = 0; restart < opt.restarts; ++restart) {
        om_rng_t rng;
        om_rng_seed(&rng, opt.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(restart));
        const int D = std::min(opt.max_clusters, N);
        RunState run;
        run.v = initial_assignment(ds, D, &rng);
        run.theta = Eigen::MatrixXd::Zero(model.dim(), D);
        if (model.noise())
            run.theta.row(K).setConstant(model.noise_prior_mean());
        Ascent ascent(opt, model, N, progress, &total_iterations, opt.restarts, restart);
        if (!ascent.converge(run) || !ascent.improve_by_removal(run))
            return ascent.status();
        if (run.score > best.score)
            best = std::move(run);
    }
    if (!std::isfinite(best.score))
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
            out.behaviours.back().theta = best.theta.col(hard[i]).head(K);
        }
    for (int i = 0; i < N; ++i)
        out.assignment.push_back(remap[hard[i]]);
    out.iterations = total_iterations;
    out.objective = best.score;
    out.gradient_norm = best.grad_norm;
    if (!(st = finish_result(mdp, out)))
        return st;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

Expected<double> memtirl_partition_score(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const std::vector<int> &assignment, const MemtirlOptions &opt)
{
    Status st = check_options(opt);
    if (!st)
        return st;
    const int N = static_cast<int>(demos.size());
    if (static_cast<int>(assignment.size()) != N || N == 0)
        return Status::invalid("memtirl: the assignment needs one cluster per demonstration");
    int D = 0;
    for (int c : assignment) {
        if (c < 0)
            return Status::invalid("memtirl: cluster indices must be >= 0");
        D = std::max(D, c + 1);
    }
    std::vector<int> used(D, 0);
    for (int c : assignment)
        used[c] = 1;
    for (int d = 0; d < D; ++d)
        if (!used[d])
            return Status::invalid("memtirl: every cluster index below the largest must hold a demonstration");
    ClusterModel model(mdp, opt);
    if (!(st = model.prepare(demos)))
        return st;
    RunState run;
    run.v = Eigen::MatrixXd::Zero(D, N);
    for (int i = 0; i < N; ++i)
        run.v(assignment[i], i) = 1.0;
    run.theta = Eigen::MatrixXd::Zero(model.dim(), D);
    if (model.noise())
        run.theta.row(mdp.num_features).setConstant(model.noise_prior_mean());
    int total = 0;
    ProgressCallback none;
    Ascent ascent(opt, model, N, none, &total, 1, 0);
    for (int it = 0; it < opt.max_outer_iterations; ++it) {
        if (!ascent.fit_thetas(run))
            return ascent.status();
        if (run.grad_norm < opt.gradient_tolerance)
            break;
    }
    run.J = ascent.objective(run);
    if (!ascent.update_score(run))
        return ascent.status();
    return run.score;
}

namespace detail {

int memtirl_param_dim(const TabularMdp &mdp, const MemtirlOptions &options)
{
    return mdp.num_features + (noise_active(options) ? 1 : 0);
}

struct MemtirlSession::Impl {
    Impl(const TabularMdp &m, const MemtirlOptions &o) : mdp(m), opt(o), model(m, o) {}
    const TabularMdp &mdp;
    MemtirlOptions opt;
    ClusterModel model;
    int n = 0;
};

MemtirlSession::MemtirlSession() = default;
MemtirlSession::~MemtirlSession() = default;

Status MemtirlSession::prepare(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                               const MemtirlOptions &options)
{
    Status st = check_options(options);
    if (!st)
        return st;
    impl_ = std::make_unique<Impl>(mdp, options);
    impl_->n = static_cast<int>(demos.size());
    return impl_->model.prepare(demos);
}

Status MemtirlSession::check_x(const Eigen::MatrixXd &x) const
{
    if (!impl_)
        return Status::invalid("memtirl: session not prepared");
    if (x.rows() != impl_->model.dim() || x.cols() < 1 || !x.allFinite())
        return Status::invalid("memtirl: warm-start parameters must be P x D and finite");
    return Status::ok();
}

Expected<Eigen::MatrixXd> MemtirlSession::log_likelihoods(const Eigen::MatrixXd &x)
{
    Status st = check_x(x);
    if (!st)
        return st;
    Eigen::MatrixXd ll(x.cols(), impl_->n);
    for (int d = 0; d < x.cols(); ++d) {
        if (!(st = impl_->model.evaluate(x.col(d))))
            return st;
        ll.row(d) = impl_->model.log_likelihoods().transpose();
    }
    return ll;
}

/** L-BFGS iterations of the screen of a deletion in a warm update (a third
 *  of MemtirlOptions::theta_iterations' default). */
constexpr int kWarmRemovalScreen = 10;

// The warm start's counterpart of one restart of memtirl_learn: the same
// ascent and moves, from a given state (docs/learner-daemon.md, "Incremental mode").
Expected<MemtirlRefined> MemtirlSession::refine(const MemtirlStart &start, bool removal, int max_outer,
                                                const ProgressCallback &progress, int *iterations, double bar)
{
    Status st = check_x(start.x);
    if (!st)
        return st;
    const int N = impl_->n, K = impl_->mdp.num_features;
    if (!(st = check_v(start.v, static_cast<int>(start.x.cols()), N)))
        return st;
    MemtirlOptions opt = impl_->opt;
    if (max_outer > 0)
        opt.max_outer_iterations = std::min(opt.max_outer_iterations, max_outer);
    RunState run;
    run.theta = start.x;
    run.v = start.v;
    Ascent ascent(opt, impl_->model, N, progress, iterations, 1, 0);
    ascent.set_removal_screen(kWarmRemovalScreen);
    bool below = false;
    if (!ascent.converge(run) ||
        !(removal ? ascent.improve_by_removal(run) : ascent.update_score_unless_below(run, bar, &below)))
        return ascent.status();
    if (!std::isfinite(run.score))
        return Status::error(ErrorCode::kNumerical, "memtirl: objective is not finite");
    MemtirlRefined out;
    out.below_bar = below;
    out.result.method = "memtirl";
    const int D = static_cast<int>(run.v.rows());
    std::vector<int> hard(N), remap(D, -1), cols;
    for (int i = 0; i < N; ++i)
        run.v.col(i).maxCoeff(&hard[i]);
    for (int i = 0; i < N; ++i)
        if (remap[hard[i]] < 0) {
            remap[hard[i]] = static_cast<int>(cols.size());
            cols.push_back(hard[i]);
            out.result.behaviours.emplace_back();
            out.result.behaviours.back().theta = run.theta.col(hard[i]).head(K);
        }
    out.x.resize(run.theta.rows(), static_cast<int>(cols.size()));
    for (size_t q = 0; q < cols.size(); ++q)
        out.x.col(static_cast<int>(q)) = run.theta.col(cols[q]);
    out.demo_ll.resize(N);
    for (int i = 0; i < N; ++i) {
        out.result.assignment.push_back(remap[hard[i]]);
        out.demo_ll(i) = run.ll(hard[i], i);
    }
    out.result.iterations = *iterations;
    out.result.objective = run.score;
    out.result.gradient_norm = run.grad_norm;
    return out;
}

} // namespace detail

namespace {

class MemtirlMethod final : public Method {
public:
    std::string name() const override { return "memtirl"; }
    std::string description() const override
    {
        return "ME-MTIRL (number of behaviours learned, up to max_clusters); params: lambda, "
               "prior_sigma, v_step, restarts, theta_iterations, prune_mass, gradient_tolerance, "
               "assignment_tolerance, objective_tolerance, likelihood (0 causal, 1 trajectory), "
               "selection (0 lambda: the first version; 1 evidence, default: Dirichlet-process posterior "
               "with Laplace-integrated weights and a noise-aware likelihood), noise (0/1), noise_prior_mean, "
               "noise_prior_sigma, alpha (DP concentration)";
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
