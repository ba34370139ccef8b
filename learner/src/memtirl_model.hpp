// The per-cluster model of ME-MTIRL and the parts of the evidence score
// computed from it (private header of memtirl.cpp; docs/memtirl.md, section 11).
#ifndef MEMTIRL_LEARNER_MEMTIRL_MODEL_HPP
#define MEMTIRL_LEARNER_MEMTIRL_MODEL_HPP

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "likelihood.hpp"
#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/memtirl.hpp"
#include "vecmath.hpp"

namespace memtirl::learner::memtirl_detail {

inline double prior_precision(double sigma) { return sigma > 0.0 ? 1.0 / (sigma * sigma) : 0.0; }

inline double softplus(double x) { return x > 0.0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }

inline bool noise_active(const MemtirlOptions &o)
{
    return o.selection == MemtirlSelection::kEvidence && o.noise && o.likelihood == LikelihoodModel::kCausal;
}

// The per-cluster likelihood: the plain MaxEnt one (parameters theta), or the
// noise-aware causal one (parameters [theta; eta], epsilon = sigmoid(eta)):
//   p~_t = (1 - epsilon) pi_theta(a_t|s_t) + epsilon / |A(s_t)|.
// Its exact gradient: with g_t = (1 - epsilon) pi_t / p~_t,
//   d log p~_t / dtheta = g_t d log pi_t / dtheta  (the causal reverse pass
//   with per-step weights), d log p~_t / d eta = 1 - epsilon - g_t.
class ClusterModel {
public:
    ClusterModel(const TabularMdp &mdp, const MemtirlOptions &o)
        : mdp_(mdp), noise_(noise_active(o)), K_(mdp.num_features), causal_(mdp, 1.0),
          prec_(prior_precision(o.prior_sigma)), mu_(o.noise_prior_mean),
          eta_prec_(prior_precision(o.noise_prior_sigma)), sigma_(o.prior_sigma), eta_sigma_(o.noise_prior_sigma)
    {
        if (!noise_)
            plain_ = make_likelihood(mdp, o.likelihood);
    }

    int dim() const { return K_ + (noise_ ? 1 : 0); }
    bool noise() const { return noise_; }
    double noise_prior_mean() const { return mu_; }

    Status prepare(const std::vector<Trajectory> &demos)
    {
        if (!noise_)
            return plain_->prepare(demos);
        Status st = causal_.prepare(demos);
        if (!st)
            return st;
        const int N = causal_.num_demos();
        log_n_.assign(N, Eigen::VectorXd());
        g_.assign(N, Eigen::VectorXd());
        for (int i = 0; i < N; ++i) {
            const std::vector<int> &rows = causal_.demo_rows(i);
            log_n_[i].resize(static_cast<int>(rows.size()));
            for (size_t t = 0; t < rows.size(); ++t) {
                int s = mdp_.row_state[rows[t]];
                log_n_[i](static_cast<int>(t)) =
                    std::log(static_cast<double>(mdp_.state_row_begin[s + 1] - mdp_.state_row_begin[s]));
            }
        }
        return Status::ok();
    }

    /** Prior standard deviation of every parameter. */
    Eigen::VectorXd prior_sd() const
    {
        Eigen::VectorXd sd = Eigen::VectorXd::Constant(dim(), sigma_);
        if (noise_)
            sd(K_) = eta_sigma_;
        return sd;
    }

    Status evaluate(const Eigen::VectorXd &x)
    {
        if (!noise_)
            return plain_->evaluate(x);
        if (x.size() != K_ + 1 || !std::isfinite(x(K_)))
            return Status::invalid("memtirl: the noise-aware model needs K + 1 finite parameters");
        Status st = causal_.backward(x.head(K_));
        if (!st)
            return st;
        const double eta = x(K_);
        eps_ = 1.0 / (1.0 + std::exp(-eta));
        const double log_eps = -softplus(-eta), log_keep = -softplus(eta);
        const int N = causal_.num_demos();
        ll_.resize(N);
        // log p~_t = max(a, b) + log(1 + u), u = exp(-|a - b|), and
        // g_t = exp(a - log p~_t) = 1 / (1 + u) or u / (1 + u): one vector
        // exp and one vector log per demonstration.
        for (int i = 0; i < N; ++i) {
            Eigen::VectorXd lp = causal_.step_log_policy(i);
            const int T = static_cast<int>(lp.size());
            Eigen::ArrayXd a = log_keep + lp.array(), b = log_eps - log_n_[i].array();
            Eigen::ArrayXd u = -(a - b).abs(), l1(T);
            vecmath::exp(u.data(), u.data(), T);
            l1 = 1.0 + u;
            vecmath::log(l1.data(), l1.data(), T);
            g_[i].resize(T);
            double acc = 0.0;
            for (int t = 0; t < T; ++t) {
                g_[i](t) = (a(t) >= b(t) ? 1.0 : u(t)) / (1.0 + u(t));
                acc += std::max(a(t), b(t)) + l1(t);
            }
            ll_(i) = acc;
        }
        return Status::ok();
    }

    Eigen::VectorXd log_likelihoods() { return noise_ ? ll_ : plain_->log_likelihoods(); }

    /** d/dx of sum_i w_i log P_x(y_i). */
    Eigen::VectorXd gradient(const Eigen::VectorXd &w)
    {
        if (!noise_)
            return plain_->gradient(w);
        const int N = causal_.num_demos();
        std::vector<Eigen::VectorXd> ws(N);
        double d_eta = 0.0;
        for (int i = 0; i < N; ++i) {
            ws[i] = w(i) * g_[i];
            if (w(i) != 0.0)
                d_eta += w(i) * ((1.0 - eps_) * g_[i].size() - g_[i].sum());
        }
        Eigen::VectorXd out(K_ + 1);
        out.head(K_) = causal_.gradient_per_step(ws);
        out(K_) = d_eta;
        return out;
    }

    double log_prior(const Eigen::VectorXd &x) const
    {
        double lp = -0.5 * prec_ * x.head(K_).squaredNorm();
        if (noise_)
            lp -= 0.5 * eta_prec_ * (x(K_) - mu_) * (x(K_) - mu_);
        return lp;
    }

    Eigen::VectorXd grad_log_prior(const Eigen::VectorXd &x) const
    {
        Eigen::VectorXd g = -prec_ * x;
        if (noise_)
            g(K_) = -eta_prec_ * (x(K_) - mu_);
        return g;
    }

private:
    const TabularMdp &mdp_;
    bool noise_;
    int K_;
    std::unique_ptr<Likelihood> plain_;
    CausalMaxEnt causal_;
    double prec_, mu_, eta_prec_, eps_ = 0.0;
    double sigma_, eta_sigma_;
    Eigen::VectorXd ll_;
    std::vector<Eigen::VectorXd> log_n_, g_;
};

// What integrating each demonstration's assignment out adds to the
// classification score (docs/memtirl.md, section 11.3a): with the mixture
// weights pi at the cluster shares,
//   sum_i log sum_d pi_d P_d(y_i)  -  sum_i sum_d v_{d,i} [log P_d(y_i) + log pi_d]  >= 0
// (Gibbs' inequality), 0 when every demonstration is explained by one cluster
// only. The classification score charges an ambiguous demonstration log 1/pi_d
// for a choice the data do not make; the mixture likelihood does not.
inline double assignment_gain(const Eigen::MatrixXd &ll, const Eigen::MatrixXd &v, const Eigen::VectorXd &pi)
{
    double gain = 0.0;
    const int D = static_cast<int>(ll.rows());
    for (int i = 0; i < ll.cols(); ++i) {
        double m = -std::numeric_limits<double>::infinity();
        for (int d = 0; d < D; ++d)
            if (pi(d) > 0.0)
                m = std::max(m, ll(d, i) + std::log(pi(d)));
        double acc = 0.0, cls = 0.0;
        for (int d = 0; d < D; ++d)
            if (pi(d) > 0.0) {
                acc += std::exp(ll(d, i) + std::log(pi(d)) - m);
                cls += v(d, i) * (ll(d, i) + std::log(pi(d)));
            }
        gain += m + std::log(acc) - cls;
    }
    return gain;
}

// The Occam factor of one cluster in the Laplace approximation of its
// marginal likelihood under the Gaussian prior N(0, S^2):
//   log int prod_i P_x(y_i)^{w_i} N(x; 0, S^2) dx
//     ~ sum_i w_i ll_i(x^) + log prior(x^) [both already in J]
//       + (P/2) log 2pi - (1/2) log det(H + S^-2) - (P/2) log 2pi - log det S
//     = ... - (1/2) log det(I + S H S),
// H = -d^2/dx^2 sum_i w_i ll_i at x^, by central differences of the exact
// gradient (2P gradient evaluations). Directions the data do not inform cost
// nothing; a direction known to precision h^(-1/2) costs (1/2) log(1 + s^2 h).
inline Expected<double> occam_factor(ClusterModel &model, const Eigen::VectorXd &x, const Eigen::VectorXd &w,
                              const Eigen::VectorXd &prior_sd)
{
    const int P = static_cast<int>(x.size());
    Eigen::MatrixXd H(P, P);
    for (int j = 0; j < P; ++j) {
        const double h = 1e-4 * std::max(1.0, std::fabs(x(j)));
        Eigen::VectorXd xp = x, xm = x;
        xp(j) += h;
        xm(j) -= h;
        Status st = model.evaluate(xp);
        if (!st)
            return st;
        Eigen::VectorXd gp = model.gradient(w);
        if (!(st = model.evaluate(xm)))
            return st;
        Eigen::VectorXd gm = model.gradient(w);
        H.col(j) = -(gp - gm) / (2.0 * h);
    }
    Eigen::MatrixXd M = prior_sd.asDiagonal() * (0.5 * (H + H.transpose())) * prior_sd.asDiagonal();
    M += Eigen::MatrixXd::Identity(P, P);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M, Eigen::EigenvaluesOnly);
    if (es.info() != Eigen::Success)
        return Status::error(ErrorCode::kNumerical, "memtirl: Hessian eigenvalues did not converge");
    // Below 1 only where x^ is not a local maximum in that direction (the
    // noise-aware likelihood is not concave); such a direction is charged nothing.
    double logdet = 0.0;
    for (int j = 0; j < P; ++j)
        logdet += std::log(std::max(es.eigenvalues()(j), 1.0));
    return -0.5 * logdet;
}

} // namespace memtirl::learner::memtirl_detail
#endif
