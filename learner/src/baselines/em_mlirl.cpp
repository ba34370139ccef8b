#include "memtirl/learner/baselines/em_mlirl.hpp"

#include <chrono>
#include <functional>
#include <cmath>
#include <limits>
#include <string>

#include "memtirl/learner/baselines/boltzmann.hpp"
#include "memtirl/learner/lbfgs.hpp"

namespace memtirl::learner::baselines {
namespace {

Status check_options(const EmMlirlOptions &o) {
    if (o.clusters < 1) return Status::invalid("clusters must be at least 1");
    if (!(o.beta > 0.0) || !std::isfinite(o.beta)) return Status::invalid("beta must be positive");
    if (o.restarts < 1) return Status::invalid("restarts must be at least 1");
    if (o.em_iterations < 1) return Status::invalid("em_iterations must be at least 1");
    if (o.mstep_iterations < 1) return Status::invalid("mstep_iterations must be at least 1");
    if (!(o.tolerance >= 0.0)) return Status::invalid("tolerance must be non-negative");
    if (!(o.l2 >= 0.0) || !std::isfinite(o.l2)) return Status::invalid("l2 must be non-negative and finite");
    if (!(o.init_scale >= 0.0) || !std::isfinite(o.init_scale))
        return Status::invalid("init_scale must be non-negative and finite");
    return Status::ok();
}

// E-step on per-cluster log-likelihoods ll (N x D): responsibilities and the
// mixture log-likelihood.
double e_step(const Eigen::MatrixXd &ll, const Eigen::VectorXd &rho, Eigen::MatrixXd &z) {
    const int N = static_cast<int>(ll.rows()), D = static_cast<int>(ll.cols());
    z.resize(N, D);
    double total = 0.0;
    Eigen::VectorXd row(D);
    for (int i = 0; i < N; ++i) {
        for (int d = 0; d < D; ++d)
            row[d] = rho[d] > 0.0 ? std::log(rho[d]) + ll(i, d)
                                  : -std::numeric_limits<double>::infinity();
        const double lse = log_sum_exp(row);
        total += lse;
        for (int d = 0; d < D; ++d) z(i, d) = std::exp(row[d] - lse);
    }
    return total;
}

// One cluster's M-step objective on row weights w (= counts^T z_d), scaled by
// 1/scale, with the warm-started solution kept in sol.
struct ClusterObjective {
    const TabularMdp *mdp;
    Eigen::VectorXd w;
    double scale;
    double penalty; ///< l2 * total steps / D, the cluster's share of the penalty
    double beta;
    BoltzmannSolution *sol;
    Status error;
    /// Asked before every solve: one M-step can take minutes on a large MDP,
    /// and a cancel must not wait for the EM iteration to end.
    const std::function<bool()> *still_wanted = nullptr;

    double operator()(const Eigen::VectorXd &theta, Eigen::VectorXd &grad) {
        if (error && still_wanted && !(*still_wanted)())
            error = Status::error(ErrorCode::kCancelled, "cancelled");
        if (!error) { // cancelled, or an earlier solve failed: no more work
            grad.setZero(theta.size());
            return -std::numeric_limits<double>::infinity();
        }
        Status st = solve_boltzmann(*mdp, theta, beta, Backup::kSoft, true, *sol);
        if (!st) {
            // Soft values of a finite theta always exist; a failure here is a
            // solver problem, reported after the optimiser returns.
            error = st;
            grad.setZero(theta.size());
            return -std::numeric_limits<double>::infinity();
        }
        grad = (sol->dlog_pi.transpose() * w - penalty * theta) / scale;
        return (w.dot(sol->log_pi) - 0.5 * penalty * theta.squaredNorm()) / scale;
    }
};

} // namespace

Expected<double> em_mlirl_log_likelihood(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const Eigen::MatrixXd &theta, const Eigen::VectorXd &rho,
                                         double beta, Eigen::MatrixXd *responsibilities) {
    Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
    if (!counts) return counts.status();
    if (theta.rows() != mdp.num_features || theta.cols() < 1 || rho.size() != theta.cols())
        return Status::invalid("theta must be K x D and rho must have D entries");
    if (!(rho.array() >= 0.0).all() || std::abs(rho.sum() - 1.0) > 1e-9)
        return Status::invalid("rho must be a probability vector");
    Eigen::MatrixXd ll(counts->rows(), theta.cols());
    for (int d = 0; d < theta.cols(); ++d) {
        BoltzmannSolution sol;
        if (Status st = solve_boltzmann(mdp, theta.col(d), beta, Backup::kSoft, false, sol); !st)
            return st;
        ll.col(d) = demo_log_likelihoods(*counts, sol);
    }
    Eigen::MatrixXd z;
    const double total = e_step(ll, rho, z);
    if (responsibilities) *responsibilities = z;
    return total;
}

Expected<double> em_mlirl_weighted_log_likelihood(const TabularMdp &mdp,
                                                  const std::vector<Trajectory> &demos,
                                                  const Eigen::VectorXd &weights,
                                                  const Eigen::VectorXd &theta, double beta,
                                                  Eigen::VectorXd *grad) {
    Expected<Eigen::MatrixXd> counts = row_counts(mdp, demos);
    if (!counts) return counts.status();
    if (weights.size() != counts->rows()) return Status::invalid("one weight per demonstration");
    BoltzmannSolution sol;
    if (Status st = solve_boltzmann(mdp, theta, beta, Backup::kSoft, grad != nullptr, sol); !st)
        return st;
    const Eigen::VectorXd w = counts->transpose() * weights;
    if (grad) *grad = sol.dlog_pi.transpose() * w;
    return w.dot(sol.log_pi);
}

Expected<MultiTaskResult> em_mlirl_learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                         const EmMlirlOptions &options,
                                         const ProgressCallback &progress) {
    const auto t0 = std::chrono::steady_clock::now();
    if (Status st = check_options(options); !st) return st;
    Expected<Eigen::MatrixXd> counts_or = row_counts(mdp, demos);
    if (!counts_or) return counts_or.status();
    const Eigen::MatrixXd &counts = *counts_or;
    const int N = static_cast<int>(counts.rows());
    const int K = mdp.num_features;
    const int D = options.clusters;
    const Eigen::VectorXd steps = counts.rowwise().sum();
    const double penalty = options.l2 * steps.sum() / D;
    auto penalised = [&](double loglik, const Eigen::MatrixXd &theta) {
        return loglik - 0.5 * penalty * theta.squaredNorm();
    };

    Random rng(options.seed);
    double best_total = -std::numeric_limits<double>::infinity();
    Eigen::MatrixXd best_theta, best_z;
    int total_iterations = 0;
    const int planned = options.restarts * options.em_iterations;
    // The latest report, repeated while an EM iteration runs so that the
    // callback (which may cancel) is asked at every solve.
    Progress last;
    const std::function<bool()> still_wanted = [&] { return !progress || progress(last); };

    for (int restart = 0; restart < options.restarts; ++restart) {
        Eigen::MatrixXd theta(K, D);
        for (int d = 0; d < D; ++d)
            for (int k = 0; k < K; ++k)
                theta(k, d) = options.init_scale * (2.0 * rng.uniform() - 1.0);
        Eigen::VectorXd rho = Eigen::VectorXd::Constant(D, 1.0 / D);
        std::vector<BoltzmannSolution> sols(static_cast<size_t>(D));
        Eigen::MatrixXd ll(N, D), z;
        for (int d = 0; d < D; ++d) {
            if (Status st = solve_boltzmann(mdp, theta.col(d), options.beta, Backup::kSoft, false,
                                            sols[static_cast<size_t>(d)]);
                !st)
                return st;
            ll.col(d) = demo_log_likelihoods(counts, sols[static_cast<size_t>(d)]);
        }
        double total = penalised(e_step(ll, rho, z), theta);
        for (int it = 0; it < options.em_iterations; ++it) {
            // M-step.
            rho = z.colwise().sum().transpose() / N;
            for (int d = 0; d < D; ++d) {
                const double mass = z.col(d).dot(steps);
                if (mass < 1e-9) continue; // an empty cluster has no likelihood to climb
                ClusterObjective obj{&mdp, counts.transpose() * z.col(d), mass, penalty, options.beta,
                                     &sols[static_cast<size_t>(d)], Status::ok(), &still_wanted};
                LbfgsOptions lo;
                lo.max_iterations = options.mstep_iterations;
                lo.gradient_tolerance = 1e-8;
                Eigen::VectorXd x = theta.col(d);
                lbfgs_maximize([&obj](const Eigen::VectorXd &v, Eigen::VectorXd &g) { return obj(v, g); },
                               x, lo);
                if (!obj.error) return obj.error;
                theta.col(d) = x;
                // The optimiser's last evaluation need not be at x.
                if (Status st = solve_boltzmann(mdp, x, options.beta, Backup::kSoft, false,
                                                sols[static_cast<size_t>(d)]);
                    !st)
                    return st;
            }
            // E-step.
            for (int d = 0; d < D; ++d) ll.col(d) = demo_log_likelihoods(counts, sols[static_cast<size_t>(d)]);
            const double next = penalised(e_step(ll, rho, z), theta);
            const double gain = next - total;
            total = next;
            ++total_iterations;
            last.iteration = total_iterations;
            last.objective = total / N;
            last.clusters = D;
            last.progress = std::min(1.0, static_cast<double>(restart * options.em_iterations + it + 1) / planned);
            if (!still_wanted()) return Status::error(ErrorCode::kCancelled, "cancelled");
            if (gain <= options.tolerance * std::max(1.0, std::abs(total))) break;
        }
        if (total > best_total) {
            best_total = total;
            best_theta = theta;
            best_z = z;
        }
    }
    if (!std::isfinite(best_total))
        return Status::error(ErrorCode::kNumerical, "EM-MLIRL: non-finite objective");

    // Hard assignment to the most responsible cluster; clusters nobody chose are dropped.
    std::vector<int> raw(static_cast<size_t>(N));
    std::vector<int> used(static_cast<size_t>(D), -1);
    MultiTaskResult result;
    result.method = "emmlirl";
    for (int i = 0; i < N; ++i) {
        int d = 0;
        best_z.row(i).maxCoeff(&d);
        if (used[static_cast<size_t>(d)] < 0) {
            used[static_cast<size_t>(d)] = static_cast<int>(result.behaviours.size());
            LearnedBehaviour b;
            b.theta = best_theta.col(d);
            result.behaviours.push_back(std::move(b));
        }
        raw[static_cast<size_t>(i)] = used[static_cast<size_t>(d)];
    }
    result.assignment = raw;
    result.iterations = total_iterations;
    result.objective = best_total / N;
    if (Status st = finish_result(mdp, result); !st) return st;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

Expected<EmMlirlOptions> em_mlirl_options_from(const MethodOptions &options) {
    if (Status st = check_params(options, {"clusters", "beta", "restarts", "mstep_iterations",
                                           "tolerance", "init_scale", "l2"});
        !st)
        return st;
    EmMlirlOptions o;
    o.seed = options.seed;
    const double clusters = param_or(options, "clusters", o.clusters);
    if (clusters != std::floor(clusters) || clusters < 1 || clusters > options.max_clusters)
        return Status::invalid("clusters must be an integer in [1, max_clusters = " +
                               std::to_string(options.max_clusters) + "]");
    o.clusters = static_cast<int>(clusters);
    if (options.max_iterations < 0) return Status::invalid("max_iterations must be non-negative");
    if (options.max_iterations > 0) o.em_iterations = options.max_iterations;
    o.beta = param_or(options, "beta", o.beta);
    const double restarts = param_or(options, "restarts", o.restarts);
    const double msteps = param_or(options, "mstep_iterations", o.mstep_iterations);
    if (restarts != std::floor(restarts) || restarts < 1 || restarts > 1000)
        return Status::invalid("restarts must be an integer in [1, 1000]");
    if (msteps != std::floor(msteps) || msteps < 1 || msteps > 100000)
        return Status::invalid("mstep_iterations must be an integer in [1, 100000]");
    o.restarts = static_cast<int>(restarts);
    o.mstep_iterations = static_cast<int>(msteps);
    o.tolerance = param_or(options, "tolerance", o.tolerance);
    o.init_scale = param_or(options, "init_scale", o.init_scale);
    o.l2 = param_or(options, "l2", o.l2);
    if (Status st = check_options(o); !st) return st;
    return o;
}

} // namespace memtirl::learner::baselines

namespace memtirl::learner {
namespace {
class EmMlirlMethod final : public Method {
public:
    std::string name() const override { return "emmlirl"; }
    std::string description() const override {
        return "EM-MLIRL (Babes-Vroman et al. 2011): EM over a fixed number of Boltzmann/soft-Bellman "
               "ML-IRL clusters; params clusters (2), beta (10), restarts (3), mstep_iterations (10), "
               "tolerance (1e-6), init_scale (0.5), l2 (1e-3); max_iterations = EM iterations (30)";
    }
    Expected<MultiTaskResult> learn(const TabularMdp &mdp, const std::vector<Trajectory> &demos,
                                    const MethodOptions &options,
                                    const ProgressCallback &progress) const override {
        Expected<baselines::EmMlirlOptions> o = baselines::em_mlirl_options_from(options);
        if (!o) return o.status();
        return baselines::em_mlirl_learn(mdp, demos, *o, progress);
    }
};
} // namespace

std::unique_ptr<Method> make_em_mlirl_method() { return std::make_unique<EmMlirlMethod>(); }
} // namespace memtirl::learner
