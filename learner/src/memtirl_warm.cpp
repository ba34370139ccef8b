// Incremental ME-MTIRL: the warm-started update of the learner daemon's
// incremental mode (docs/learner-daemon.md, "Incremental mode").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "demo_set.hpp"
#include "memtirl/learner/memtirl.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl_internal.hpp"

namespace memtirl::learner {

namespace {

using detail::MemtirlRefined;
using detail::MemtirlStart;

// Mirror ascent multiplies v, so an entry at 0 could never grow again: every
// demonstration keeps this much mass spread over the clusters it is not in.
constexpr double kShare = 1e-6;

Eigen::MatrixXd one_hot_v(const std::vector<int> &hard, int D)
{
    const int N = static_cast<int>(hard.size());
    if (D == 1)
        return Eigen::MatrixXd::Ones(1, N);
    Eigen::MatrixXd v = Eigen::MatrixXd::Constant(D, N, kShare / (D - 1));
    for (int i = 0; i < N; ++i)
        v(hard[i], i) = 1.0 - kShare;
    return v;
}

// The previous model's parameters in the shape the options need: a missing
// noise row starts at its prior mean, an extra one is dropped.
Eigen::MatrixXd warm_parameters(const TabularMdp &mdp, const MemtirlOptions &opt, const Eigen::MatrixXd &theta)
{
    const int K = mdp.num_features, P = detail::memtirl_param_dim(mdp, opt);
    Eigen::MatrixXd x(P, theta.cols());
    x.topRows(K) = theta.topRows(K);
    if (P > K)
        x.row(K) = theta.rows() > K ? Eigen::RowVectorXd(theta.row(K))
                                    : Eigen::RowVectorXd::Constant(theta.cols(), opt.noise_prior_mean);
    return x;
}

// Demonstrations the previous model saw keep their behaviour; a new one goes
// to the behaviour with the highest log P(y) + log pi (pi from the old counts).
Expected<std::vector<int>> warm_assignment(detail::MemtirlSession &session, const Eigen::MatrixXd &x,
                                           const std::vector<int> &old)
{
    const int D = static_cast<int>(x.cols()), N = static_cast<int>(old.size());
    std::vector<int> hard(old);
    Eigen::VectorXd count = Eigen::VectorXd::Ones(D);
    bool any_new = false;
    for (int a : old) {
        if (a >= 0)
            count(a) += 1.0;
        else
            any_new = true;
    }
    if (!any_new)
        return hard;
    Expected<Eigen::MatrixXd> ll = session.log_likelihoods(x);
    if (!ll)
        return ll.status();
    const Eigen::VectorXd log_pi = (count / count.sum()).array().log();
    for (int i = 0; i < N; ++i)
        if (hard[i] < 0)
            (ll->col(i) + log_pi).maxCoeff(&hard[i]);
    return hard;
}

// Seed sets for a new cluster, from the demonstrations the refined model
// explains worst (lowest log-likelihood per step):
//  - "nearest": the worst one and every demonstration whose per-step feature
//    counts are closer to it than to the centroid of its own behaviour (one
//    k-means step with a new centre there);
//  - "worst": the m worst, m the number of new demonstrations (at least 2,
//    at most a quarter of all).
std::vector<std::vector<int>> split_seeds(const DemoSet &ds, const MemtirlRefined &base, int num_new, int tries)
{
    const int N = ds.n, D = static_cast<int>(base.x.cols());
    std::vector<std::vector<int>> out;
    if (N < 4 || tries <= 0)
        return out;
    Eigen::MatrixXd X = ds.F;
    Eigen::VectorXd r(N);
    for (int i = 0; i < N; ++i) {
        X.col(i) /= std::max(1, ds.steps[i]);
        r(i) = base.demo_ll(i) / std::max(1, ds.steps[i]);
    }
    std::vector<int> order(N);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return r(a) < r(b); });
    Eigen::MatrixXd centre = Eigen::MatrixXd::Zero(X.rows(), D);
    Eigen::VectorXd size = Eigen::VectorXd::Zero(D);
    for (int i = 0; i < N; ++i) {
        centre.col(base.result.assignment[i]) += X.col(i);
        size(base.result.assignment[i]) += 1.0;
    }
    for (int d = 0; d < D; ++d)
        centre.col(d) /= std::max(1.0, size(d));
    const int i0 = order[0];
    std::vector<int> nearest;
    for (int i = 0; i < N; ++i)
        if (i == i0 || (X.col(i) - X.col(i0)).squaredNorm() <
                           (X.col(i) - centre.col(base.result.assignment[i])).squaredNorm())
            nearest.push_back(i);
    if (nearest.size() >= 2 && static_cast<int>(nearest.size()) < N)
        out.push_back(nearest);
    const int m = std::clamp(num_new, 2, std::max(2, N / 4));
    std::vector<int> worst(order.begin(), order.begin() + m);
    std::sort(worst.begin(), worst.end());
    std::vector<int> sorted_nearest = nearest;
    std::sort(sorted_nearest.begin(), sorted_nearest.end());
    if (worst != sorted_nearest)
        out.push_back(worst);
    if (static_cast<int>(out.size()) > tries)
        out.resize(tries);
    return out;
}

MemtirlStart split_start(const MemtirlRefined &base, const std::vector<int> &seed, double noise_mean, int K)
{
    const int D = static_cast<int>(base.x.cols());
    std::vector<int> hard = base.result.assignment;
    for (int i : seed)
        hard[i] = D;
    MemtirlStart s;
    s.x.resize(base.x.rows(), D + 1);
    s.x.leftCols(D) = base.x;
    s.x.col(D).setZero();
    if (base.x.rows() > K)
        s.x(K, D) = noise_mean;
    s.v = one_hot_v(hard, D + 1);
    return s;
}

// Do the demonstrations the previous model saw keep their partition (up to
// the names of the behaviours), with no behaviour lost?
bool same_partition(const std::vector<int> &before, const std::vector<int> &after, int clusters_before,
                    int clusters_after)
{
    if (clusters_after != clusters_before)
        return false;
    std::vector<int> to(clusters_before, -1), from(clusters_after, -1);
    for (size_t i = 0; i < before.size(); ++i) {
        const int a = before[i], b = after[i];
        if (a < 0)
            continue;
        if ((to[a] >= 0 && to[a] != b) || (from[b] >= 0 && from[b] != a))
            return false;
        to[a] = b;
        from[b] = a;
    }
    return true;
}

MemtirlStart state_of(const MemtirlRefined &r)
{
    MemtirlStart s;
    s.x = r.x;
    s.v = one_hot_v(r.result.assignment, static_cast<int>(r.x.cols()));
    return s;
}

/** Outer iterations a split candidate gets before it is compared. */
constexpr int kScreenIterations = 3;

} // namespace

Expected<MultiTaskResult> memtirl_learn_warm(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                             const MemtirlOptions &opt, const MemtirlWarmStart &warm,
                                             const ProgressCallback &progress, MemtirlWarmReport *report)
{
    const auto t0 = std::chrono::steady_clock::now();
    const int N = static_cast<int>(demos.size()), K = mdp.num_features;
    const int D = static_cast<int>(warm.theta.cols());
    if (D < 1 || warm.theta.rows() < K || warm.theta.rows() > K + 1 || !warm.theta.allFinite())
        return Status::invalid("memtirl warm start: theta must be K x D or (K+1) x D, D >= 1, finite");
    if (static_cast<int>(warm.assignment.size()) != N)
        return Status::invalid("memtirl warm start: one assignment per demonstration is needed");
    int num_new = 0;
    for (int a : warm.assignment) {
        if (a < -1 || a >= D)
            return Status::invalid("memtirl warm start: an assignment is outside -1..D-1");
        num_new += a < 0 ? 1 : 0;
    }
    Expected<DemoSet> ds = make_demo_set(mdp, demos);
    if (!ds)
        return ds.status();
    detail::MemtirlSession session;
    Status st = session.prepare(mdp, demos, opt);
    if (!st)
        return st;
    MemtirlStart start;
    start.x = warm_parameters(mdp, opt, warm.theta);
    Expected<std::vector<int>> hard = warm_assignment(session, start.x, warm.assignment);
    if (!hard)
        return hard.status();
    start.v = one_hot_v(*hard, D);
    int iterations = 0;
    MemtirlWarmReport rep;
    Expected<MemtirlRefined> first = session.refine(start, warm.removal_moves, 0, progress, &iterations);
    if (!first)
        return first.status();
    std::optional<MemtirlRefined> best(std::move(*first));
    rep.removal_ran = warm.removal_moves;
    // A behaviour is removed only by the removal moves (the evidence decides);
    // when they were skipped they still run if the clustering changed.
    if (!warm.removal_moves &&
        !same_partition(warm.assignment, best->result.assignment, D, static_cast<int>(best->x.cols()))) {
        Expected<MemtirlRefined> again = session.refine(state_of(*best), true, 0, progress, &iterations);
        if (!again)
            return again.status();
        best = std::move(*again);
        rep.removal_ran = true;
    }
    rep.warm_score = best->result.objective;
    // A new behaviour: clusters seeded where the model fits worst, each given
    // a few outer iterations; the best that beats the warm state on the
    // evidence is converged (with the removal moves) and kept if it still does.
    if (static_cast<int>(best->x.cols()) < opt.max_clusters) {
        std::optional<MemtirlRefined> split;
        for (const std::vector<int> &seed : split_seeds(*ds, *best, num_new, warm.split_tries)) {
            ++rep.splits_tried;
            // A candidate that cannot beat the bar is not scored in full.
            const double bar = split ? split->result.objective : best->result.objective;
            const double margin = bar + 1e-12 * std::max(1.0, std::fabs(bar));
            Expected<MemtirlRefined> cand = session.refine(split_start(*best, seed, opt.noise_prior_mean, K), false,
                                                           kScreenIterations, progress, &iterations, margin);
            if (!cand)
                return cand.status();
            if (!cand->below_bar && cand->x.cols() > best->x.cols() && cand->result.objective > margin)
                split = std::move(*cand);
        }
        if (split) {
            Expected<MemtirlRefined> full = session.refine(state_of(*split), true, 0, progress, &iterations);
            if (!full)
                return full.status();
            if (full->result.objective > best->result.objective) {
                rep.splits_accepted = full->x.cols() > best->x.cols() ? 1 : 0;
                best = std::move(*full);
            }
        }
    }
    if (report)
        *report = rep;
    MultiTaskResult out = std::move(best->result);
    if (Status fs = finish_result(mdp, out); !fs)
        return fs;
    out.iterations = iterations;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

} // namespace memtirl::learner
