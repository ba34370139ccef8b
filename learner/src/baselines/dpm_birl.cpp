#include "memtirl/learner/baselines/dpm_birl.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "memtirl/learner/baselines/boltzmann.hpp"

namespace memtirl::learner::baselines {
namespace {

constexpr double kTargetAcceptance = 0.574; // optimal for MALA (Roberts and Rosenthal 1998)
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

Status check_options(const DpmBirlOptions &o) {
    if (o.iterations < 1) return Status::invalid("iterations must be at least 1");
    if (o.burn_in < 0 || o.burn_in >= o.iterations)
        return Status::invalid("burn_in must be in [0, iterations)");
    if (!(o.alpha > 0.0) || !std::isfinite(o.alpha)) return Status::invalid("alpha must be positive");
    if (!(o.beta > 0.0) || !std::isfinite(o.beta)) return Status::invalid("beta must be positive");
    if (!(o.prior_sigma > 0.0) || !std::isfinite(o.prior_sigma))
        return Status::invalid("prior_sigma must be positive");
    if (!(o.weight_bound > 0.0)) return Status::invalid("weight_bound must be positive");
    if (!(o.step_size > 0.0) || !std::isfinite(o.step_size))
        return Status::invalid("step_size must be positive");
    if (o.weight_steps < 1) return Status::invalid("weight_steps must be at least 1");
    if (o.max_clusters < 0) return Status::invalid("max_clusters must be non-negative");
    return Status::ok();
}

struct Cluster {
    Eigen::VectorXd theta;
    BoltzmannSolution sol; ///< with gradient
    Eigen::VectorXd ll;    ///< N: log P(y_i | theta) of every demonstration
    double log_prior = 0.0;
    int n = 0;
};

class Sampler {
public:
    Sampler(const TabularMdp &mdp, const Eigen::MatrixXd &counts, const DpmBirlOptions &o)
        : mdp_(mdp), counts_(counts), o_(o), rng_(o.seed), N_(static_cast<int>(counts.rows())),
          K_(mdp.num_features) {
        // Normaliser of the truncated prior, per weight.
        log_prior_norm_ = std::log(o.prior_sigma * std::sqrt(2.0 * M_PI) *
                                   std::erf(o.weight_bound / (o.prior_sigma * std::sqrt(2.0))));
    }

    double log_prior(const Eigen::VectorXd &theta) const {
        if ((theta.array().abs() > o_.weight_bound).any()) return kNegInf;
        return -theta.squaredNorm() / (2.0 * o_.prior_sigma * o_.prior_sigma) - K_ * log_prior_norm_;
    }

    Eigen::VectorXd draw_prior() {
        Eigen::VectorXd theta(K_);
        for (int k = 0; k < K_; ++k) {
            double x = 0.0;
            do {
                x = o_.prior_sigma * rng_.normal();
            } while (std::abs(x) > o_.weight_bound);
            theta[k] = x;
        }
        return theta;
    }

    Status make_cluster(const Eigen::VectorXd &theta, Cluster &out, const BoltzmannSolution *warm) {
        if (warm) out.sol = *warm;
        if (Status st = solve_boltzmann(mdp_, theta, o_.beta, Backup::kOptimal, true, out.sol); !st)
            return st;
        out.theta = theta;
        out.ll = counts_ * out.sol.log_pi;
        out.log_prior = log_prior(theta);
        return Status::ok();
    }

    // Sequential draw from the (truncated) CRP, weights from the prior.
    Status initialise() {
        c_.assign(static_cast<size_t>(N_), -1);
        clusters_.clear();
        for (int i = 0; i < N_; ++i) {
            const int D = static_cast<int>(clusters_.size());
            const bool can_open = o_.max_clusters == 0 || D < o_.max_clusters;
            Eigen::VectorXd w(D + 1);
            for (int k = 0; k < D; ++k) w[k] = clusters_[static_cast<size_t>(k)].n;
            w[D] = can_open ? o_.alpha : 0.0;
            const int k = rng_.categorical(w);
            if (k == D) {
                Cluster cl;
                if (Status st = make_cluster(draw_prior(), cl, nullptr); !st) return st;
                clusters_.push_back(std::move(cl));
            }
            c_[static_cast<size_t>(i)] = k;
            clusters_[static_cast<size_t>(k)].n += 1;
        }
        return Status::ok();
    }

    Status assignment_sweep() {
        for (int i = 0; i < N_; ++i) {
            const int cur = c_[static_cast<size_t>(i)];
            Cluster &old = clusters_[static_cast<size_t>(cur)];
            old.n -= 1;
            const int D = static_cast<int>(clusters_.size());
            int others = 0;
            for (const Cluster &cl : clusters_) others += cl.n > 0 ? 1 : 0;
            const bool can_open = o_.max_clusters == 0 || others < o_.max_clusters;
            // Conditional prior given c_{-i}: sizes of the other clusters, alpha for a new one.
            Eigen::VectorXd w(D + 1);
            for (int k = 0; k < D; ++k) w[k] = clusters_[static_cast<size_t>(k)].n;
            w[D] = can_open ? o_.alpha : 0.0;
            const int prop = rng_.categorical(w);
            const double ll_cur = clusters_[static_cast<size_t>(cur)].ll[i];
            ++assign_proposals_;
            if (prop == D) {
                Cluster fresh;
                if (Status st = make_cluster(draw_prior(), fresh, nullptr); !st) return st;
                if (std::log(rng_.uniform()) < fresh.ll[i] - ll_cur) {
                    fresh.n = 1;
                    c_[static_cast<size_t>(i)] = D;
                    clusters_.push_back(std::move(fresh));
                    ++assign_accepted_;
                } else {
                    clusters_[static_cast<size_t>(cur)].n += 1;
                }
            } else if (prop != cur &&
                       std::log(rng_.uniform()) < clusters_[static_cast<size_t>(prop)].ll[i] - ll_cur) {
                clusters_[static_cast<size_t>(prop)].n += 1;
                c_[static_cast<size_t>(i)] = prop;
                ++assign_accepted_;
            } else {
                clusters_[static_cast<size_t>(cur)].n += 1;
                if (prop == cur) ++assign_accepted_; // a null move is an accepted one
            }
            remove_empty();
        }
        return Status::ok();
    }

    void remove_empty() {
        for (int k = static_cast<int>(clusters_.size()) - 1; k >= 0; --k) {
            if (clusters_[static_cast<size_t>(k)].n > 0) continue;
            clusters_.erase(clusters_.begin() + k);
            for (int &ci : c_)
                if (ci > k) --ci;
        }
    }

    // Row weights of the members of cluster k.
    Eigen::VectorXd member_rows(int k) const {
        // counts_ has one column per row, or per (steps to go, row) with discount 1.
        Eigen::VectorXd w = Eigen::VectorXd::Zero(counts_.cols());
        for (int i = 0; i < N_; ++i)
            if (c_[static_cast<size_t>(i)] == k) w += counts_.row(i).transpose();
        return w;
    }

    // Log posterior of cluster k's weights given its members and its gradient.
    double cluster_log_post(const Cluster &cl, const Eigen::VectorXd &rows, Eigen::VectorXd &grad) const {
        grad = cl.sol.dlog_pi.transpose() * rows - cl.theta / (o_.prior_sigma * o_.prior_sigma);
        return rows.dot(cl.sol.log_pi) + cl.log_prior;
    }

    Status weight_move(int k, double tau, bool &accepted) {
        accepted = false;
        Cluster &cl = clusters_[static_cast<size_t>(k)];
        const Eigen::VectorXd rows = member_rows(k);
        Eigen::VectorXd g;
        const double lp = cluster_log_post(cl, rows, g);
        const Eigen::VectorXd mean = cl.theta + 0.5 * tau * tau * g;
        Eigen::VectorXd prop(K_);
        for (int j = 0; j < K_; ++j) prop[j] = mean[j] + tau * rng_.normal();
        // Draw the acceptance uniform before any early exit so the random
        // stream does not depend on the box test.
        const double u = rng_.uniform();
        if ((prop.array().abs() > o_.weight_bound).any()) return Status::ok();
        Cluster next;
        next.n = cl.n;
        if (Status st = make_cluster(prop, next, &cl.sol); !st) return st;
        Eigen::VectorXd g2;
        const double lp2 = cluster_log_post(next, rows, g2);
        const Eigen::VectorXd mean2 = prop + 0.5 * tau * tau * g2;
        const double log_q_fwd = -(prop - mean).squaredNorm() / (2.0 * tau * tau);
        const double log_q_rev = -(cl.theta - mean2).squaredNorm() / (2.0 * tau * tau);
        const double log_ratio = lp2 - lp + log_q_rev - log_q_fwd;
        if (std::isfinite(log_ratio) && std::log(u) < log_ratio) {
            cl = std::move(next);
            accepted = true;
        }
        return Status::ok();
    }

    double log_posterior() const {
        const int D = static_cast<int>(clusters_.size());
        double lp = D * std::log(o_.alpha) + std::lgamma(o_.alpha) - std::lgamma(o_.alpha + N_);
        for (const Cluster &cl : clusters_) lp += std::lgamma(static_cast<double>(cl.n)) + cl.log_prior;
        for (int i = 0; i < N_; ++i) lp += clusters_[static_cast<size_t>(c_[static_cast<size_t>(i)])].ll[i];
        return lp;
    }

    const TabularMdp &mdp_;
    const Eigen::MatrixXd &counts_;
    const DpmBirlOptions &o_;
    Random rng_;
    int N_, K_;
    double log_prior_norm_ = 0.0;
    std::vector<Cluster> clusters_;
    std::vector<int> c_;
    long assign_proposals_ = 0, assign_accepted_ = 0;
};

} // namespace

Expected<double> dpm_birl_log_likelihood(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const Eigen::VectorXd &theta, double beta,
                                         Eigen::VectorXd *grad) {
    Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
    if (!counts) return counts.status();
    BoltzmannSolution sol;
    if (Status st = solve_boltzmann(mdp, theta, beta, Backup::kOptimal, grad != nullptr, sol); !st)
        return st;
    const Eigen::VectorXd w = counts->colwise().sum().transpose();
    if (grad) *grad = sol.dlog_pi.transpose() * w;
    return w.dot(sol.log_pi);
}

Expected<double> dpm_birl_log_posterior(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const std::vector<int> &c, const Eigen::MatrixXd &theta,
                                        const DpmBirlOptions &options) {
    if (Status st = check_options(options); !st) return st;
    Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
    if (!counts) return counts.status();
    const int D = static_cast<int>(theta.cols());
    if (theta.rows() != mdp.num_features || D < 1) return Status::invalid("theta must be K x D");
    if (c.size() != demos.size()) return Status::invalid("one assignment per demonstration");
    Sampler s(mdp, *counts, options);
    s.clusters_.resize(static_cast<size_t>(D));
    for (int k = 0; k < D; ++k)
        if (Status st = s.make_cluster(theta.col(k), s.clusters_[static_cast<size_t>(k)], nullptr); !st)
            return st;
    for (int ci : c) {
        if (ci < 0 || ci >= D) return Status::invalid("assignment out of range");
        s.clusters_[static_cast<size_t>(ci)].n += 1;
    }
    for (const Cluster &cl : s.clusters_)
        if (cl.n == 0) return Status::invalid("every cluster needs a demonstration");
    s.c_ = c;
    return s.log_posterior();
}

Expected<DpmBirlResult> dpm_birl_sample(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                        const DpmBirlOptions &options, const ProgressCallback &progress) {
    const auto t0 = std::chrono::steady_clock::now();
    if (Status st = check_options(options); !st) return st;
    Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
    if (!counts) return counts.status();
    const int N = static_cast<int>(counts->rows());
    Sampler s(mdp, *counts, options);
    if (Status st = s.initialise(); !st) return st;

    DpmBirlResult out;
    DpmBirlTrace &trace = out.trace;
    const int kept = options.iterations - options.burn_in;
    if (options.keep_trace) {
        trace.clusters.reserve(static_cast<size_t>(kept));
        trace.log_posterior.reserve(static_cast<size_t>(kept));
        trace.first_theta.resize(mdp.num_features, kept);
    }
    double best = s.log_posterior();
    std::vector<Eigen::VectorXd> best_theta;
    std::vector<int> best_c = s.c_;
    for (const Cluster &cl : s.clusters_) best_theta.push_back(cl.theta);

    double log_mult = 0.0;
    long w_prop = 0, w_acc = 0;
    // The latest report, repeated between the weight moves (each one a solve)
    // so that a cancel is heard within a sweep, not only after it: one sweep
    // can take a minute on a large MDP.
    Progress last;
    const Status cancelled = Status::error(ErrorCode::kCancelled, "cancelled");
    for (int sweep = 0; sweep < options.iterations; ++sweep) {
        if (Status st = s.assignment_sweep(); !st) return st;
        if (progress && !progress(last)) return cancelled;
        int props = 0, accs = 0;
        for (int k = 0; k < static_cast<int>(s.clusters_.size()); ++k) {
            const double tau = options.step_size * std::exp(log_mult) /
                               std::sqrt(static_cast<double>(s.clusters_[static_cast<size_t>(k)].n));
            for (int m = 0; m < options.weight_steps; ++m) {
                bool acc = false;
                if (progress && !progress(last)) return cancelled;
                if (Status st = s.weight_move(k, tau, acc); !st) return st;
                ++props;
                accs += acc ? 1 : 0;
            }
        }
        const bool burning = sweep < options.burn_in;
        if (burning && options.adapt_step && props > 0) {
            const double rate = static_cast<double>(accs) / props;
            log_mult += (rate - kTargetAcceptance) / std::pow(sweep + 1.0, 0.6);
        }
        if (!burning) {
            w_prop += props;
            w_acc += accs;
        }
        const double lp = s.log_posterior();
        if (lp > best) {
            best = lp;
            best_c = s.c_;
            best_theta.clear();
            for (const Cluster &cl : s.clusters_) best_theta.push_back(cl.theta);
        }
        if (options.keep_trace && !burning) {
            trace.clusters.push_back(static_cast<int>(s.clusters_.size()));
            trace.log_posterior.push_back(lp);
            trace.first_theta.col(sweep - options.burn_in) = s.clusters_[static_cast<size_t>(s.c_[0])].theta;
        }
        if (progress) {
            last.iteration = sweep + 1;
            last.objective = lp / N;
            last.clusters = static_cast<int>(s.clusters_.size());
            last.progress = static_cast<double>(sweep + 1) / options.iterations;
            if (!progress(last)) return cancelled;
        }
    }
    trace.assignment_acceptance =
        s.assign_proposals_ > 0 ? static_cast<double>(s.assign_accepted_) / s.assign_proposals_ : 0.0;
    trace.weight_acceptance = w_prop > 0 ? static_cast<double>(w_acc) / w_prop : 0.0;
    trace.step_multiplier = std::exp(log_mult);

    MultiTaskResult &r = out.result;
    r.method = "dpmbirl";
    for (const Eigen::VectorXd &th : best_theta) {
        LearnedBehaviour b;
        b.theta = th;
        r.behaviours.push_back(std::move(b));
    }
    r.assignment = best_c;
    r.iterations = options.iterations;
    r.objective = best / N;
    if (Status st = finish_result(mdp, r); !st) return st;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    trace.seconds_per_sweep = r.seconds / options.iterations;
    return out;
}

Expected<DpmBirlOptions> dpm_birl_options_from(const MethodOptions &options) {
    if (Status st = check_params(options, {"burn_in", "alpha", "beta", "prior_sigma", "weight_bound",
                                           "step_size", "adapt_step", "weight_steps"});
        !st)
        return st;
    DpmBirlOptions o;
    o.seed = options.seed;
    if (options.max_clusters < 0) return Status::invalid("max_clusters must be non-negative");
    o.max_clusters = options.max_clusters;
    if (options.max_iterations < 0) return Status::invalid("max_iterations must be non-negative");
    if (options.max_iterations > 0) o.iterations = options.max_iterations;
    auto integer = [&](const char *key, int fallback, int lo, int hi, int &dst) -> Status {
        const double v = param_or(options, key, fallback);
        if (v != std::floor(v) || v < lo || v > hi)
            return Status::invalid(std::string(key) + " must be an integer in [" + std::to_string(lo) +
                                   ", " + std::to_string(hi) + "]");
        dst = static_cast<int>(v);
        return Status::ok();
    };
    // A burn-in given alone must still fit a default run, so clamp only the default.
    const int default_burn = std::min(o.burn_in, o.iterations / 2);
    if (Status st = integer("burn_in", default_burn, 0, 100000000, o.burn_in); !st) return st;
    int adapt = 1;
    if (Status st = integer("adapt_step", 1, 0, 1, adapt); !st) return st;
    o.adapt_step = adapt == 1;
    if (Status st = integer("weight_steps", o.weight_steps, 1, 1000, o.weight_steps); !st) return st;
    o.alpha = param_or(options, "alpha", o.alpha);
    o.beta = param_or(options, "beta", o.beta);
    o.prior_sigma = param_or(options, "prior_sigma", o.prior_sigma);
    o.weight_bound = param_or(options, "weight_bound", o.weight_bound);
    o.step_size = param_or(options, "step_size", o.step_size);
    if (Status st = check_options(o); !st) return st;
    return o;
}

} // namespace memtirl::learner::baselines

namespace memtirl::learner {
namespace {
class DpmBirlMethod final : public Method {
public:
    std::string name() const override { return "dpmbirl"; }
    std::string description() const override {
        return "DPM-BIRL (Choi & Kim 2012): Dirichlet-process mixture of Boltzmann/Q* Bayesian IRL, "
               "MH cluster moves (CRP proposal) and Langevin weight moves, MAP sample; params burn_in "
               "(150), alpha (1), beta (10), prior_sigma (0.1), weight_bound (1), step_size (0.15), "
               "adapt_step (1), weight_steps (2); max_iterations = sweeps (500)";
    }
    Expected<MultiTaskResult> learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                    const MethodOptions &options,
                                    const ProgressCallback &progress) const override {
        Expected<baselines::DpmBirlOptions> o = baselines::dpm_birl_options_from(options);
        if (!o) return o.status();
        Expected<baselines::DpmBirlResult> r = baselines::dpm_birl_sample(mdp, demos, *o, progress);
        if (!r) return r.status();
        return std::move(r->result);
    }
};
} // namespace

std::unique_ptr<Method> make_dpm_birl_method() { return std::make_unique<DpmBirlMethod>(); }
} // namespace memtirl::learner
