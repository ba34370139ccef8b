// Exact sparse solvers: hard and soft value iteration, UMFPACK policy
// evaluation, forward visitation, and the trajectory-level MaxEnt passes.
#include "memtirl/learner/solvers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SparseCore>

#include "policy_eval.hpp"
#include "vecmath.hpp"

namespace memtirl::learner {

namespace {

constexpr double kTieTolerance = 1e-9;
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

Status check_discounted(const TabularMdp &mdp)
{
    if (!(mdp.discount >= 0.0 && mdp.discount < 1.0))
        return Status::invalid("the infinite-horizon solvers need a discount in [0, 1)");
    return Status::ok();
}

// Greedy policy from Q: per state the lowest action whose Q is within the tie
// tolerance of the best, so equal inputs always give the same policy.
Policy greedy(const TabularMdp &mdp, const Eigen::VectorXd &Q, Eigen::VectorXd *V)
{
    Policy pi(mdp.num_states, -1);
    if (V)
        V->setZero(mdp.num_states);
    for (int s = 0; s < mdp.num_states; ++s) {
        int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
        if (b == e)
            continue;
        double best = Q(b);
        for (int r = b + 1; r < e; ++r)
            best = std::max(best, Q(r));
        double tol = kTieTolerance * (1.0 + std::fabs(best));
        for (int r = b; r < e; ++r)
            if (Q(r) >= best - tol) {
                pi[s] = mdp.row_action[r];
                break;
            }
        if (V)
            (*V)(s) = best;
    }
    return pi;
}

} // namespace

Eigen::VectorXd row_rewards(const TabularMdp &mdp, const Eigen::VectorXd &theta)
{
    return mdp.expected_phi * theta;
}

Expected<FiniteHorizonSolution> finite_horizon_optimal(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                                       int steps, double discount)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (steps <= 0)
        return Status::invalid("finite-horizon solve needs at least one step");
    if (!(discount > 0.0 && discount <= 1.0))
        return Status::invalid("finite-horizon discount must be in (0, 1]");
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    FiniteHorizonSolution out;
    out.V.setZero(mdp.num_states, steps + 1);
    out.Q.resize(mdp.num_rows(), steps);
    out.policy.resize(steps);
    Eigen::VectorXd Vk(mdp.num_states);
    for (int k = 1; k <= steps; ++k) {
        out.Q.col(k - 1).noalias() = rbar + discount * (mdp.P * out.V.col(k - 1));
        out.policy[k - 1] = greedy(mdp, out.Q.col(k - 1), &Vk);
        // States without actions are absorbing with zero reward.
        for (int s = 0; s < mdp.num_states; ++s)
            if (mdp.state_row_begin[s] == mdp.state_row_begin[s + 1])
                Vk(s) = discount * out.V(s, k - 1);
        out.V.col(k) = Vk;
    }
    if (!out.V.allFinite())
        return Status::error(ErrorCode::kNumerical, "finite-horizon values are not finite");
    return out;
}

Expected<Eigen::VectorXd> evaluate_finite_horizon(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                                  const std::vector<Policy> &policy, double discount)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (policy.empty())
        return Status::invalid("finite-horizon evaluation needs at least one step");
    if (!(discount > 0.0 && discount <= 1.0))
        return Status::invalid("finite-horizon discount must be in (0, 1]");
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    const int *outer = mdp.P.outerIndexPtr();
    const int *inner = mdp.P.innerIndexPtr();
    const double *val = mdp.P.valuePtr();
    Eigen::VectorXd V = Eigen::VectorXd::Zero(mdp.num_states), Vn(mdp.num_states);
    for (size_t k = 1; k <= policy.size(); ++k) {
        const Policy &pi = policy[k - 1];
        if (static_cast<int>(pi.size()) != mdp.num_states)
            return Status::invalid("policy must have one entry per state");
        for (int s = 0; s < mdp.num_states; ++s) {
            if (pi[s] < 0) {
                if (mdp.state_row_begin[s + 1] > mdp.state_row_begin[s])
                    return Status::invalid("policy has no action in state " + std::to_string(s) +
                                           ", which has admissible actions");
                Vn(s) = discount * V(s);
                continue;
            }
            int r = mdp.row_of(s, pi[s]);
            if (r < 0)
                return Status::invalid("policy action " + std::to_string(pi[s]) +
                                       " is not admissible in state " + std::to_string(s));
            double acc = 0.0;
            for (int j = outer[r]; j < outer[r + 1]; ++j)
                acc += val[j] * V(inner[j]);
            Vn(s) = rbar(r) + discount * acc;
        }
        V.swap(Vn);
    }
    return V;
}

Expected<ValueFunction> value_iteration(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                        double tolerance, int max_iterations)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (!(st = check_discounted(mdp)))
        return st;
    if (!(tolerance > 0.0) || max_iterations <= 0)
        return Status::invalid("value iteration needs a positive tolerance and iteration limit");
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    ValueFunction out;
    out.V.setZero(mdp.num_states);
    Eigen::VectorXd Vn(mdp.num_states);
    for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
        out.Q.noalias() = rbar + mdp.discount * (mdp.P * out.V);
        greedy(mdp, out.Q, &Vn);
        out.residual = (Vn - out.V).lpNorm<Eigen::Infinity>();
        out.V.swap(Vn);
        if (!std::isfinite(out.residual))
            return Status::error(ErrorCode::kNumerical, "value iteration diverged");
        if (out.residual < tolerance)
            break;
    }
    out.iterations = std::min(out.iterations, max_iterations);
    out.Q.noalias() = rbar + mdp.discount * (mdp.P * out.V);
    out.policy = greedy(mdp, out.Q, nullptr);
    return out;
}

Expected<Eigen::VectorXd> evaluate_policy(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                          const Policy &policy)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (mdp.discount != 1.0 && !(st = check_discounted(mdp)))
        return st;
    if (static_cast<int>(policy.size()) != mdp.num_states)
        return Status::invalid("policy must have one entry per state");
    if (mdp.discount == 1.0)
        return evaluate_finite_horizon(mdp, theta, std::vector<Policy>(mdp.horizon, policy), 1.0);
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(mdp.num_states + mdp.num_nonzeros());
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(mdp.num_states);
    const int *outer = mdp.P.outerIndexPtr();
    const int *inner = mdp.P.innerIndexPtr();
    const double *val = mdp.P.valuePtr();
    for (int s = 0; s < mdp.num_states; ++s) {
        trip.emplace_back(s, s, 1.0);
        bool has_rows = mdp.state_row_begin[s + 1] > mdp.state_row_begin[s];
        if (policy[s] < 0) {
            if (has_rows)
                return Status::invalid("policy has no action in state " + std::to_string(s) +
                                       ", which has admissible actions");
            continue;
        }
        int r = mdp.row_of(s, policy[s]);
        if (r < 0)
            return Status::invalid("policy action " + std::to_string(policy[s]) +
                                   " is not admissible in state " + std::to_string(s));
        rhs(s) = rbar(r);
        for (int j = outer[r]; j < outer[r + 1]; ++j)
            trip.emplace_back(s, inner[j], -mdp.discount * val[j]);
    }
    Eigen::SparseMatrix<double> A(mdp.num_states, mdp.num_states);
    A.setFromTriplets(trip.begin(), trip.end()); // sums the diagonal with self-loops
    A.makeCompressed();
    return detail::solve_policy_system(A, rhs);
}

Expected<ValueFunction> optimal_policy(const TabularMdp &mdp, const Eigen::VectorXd &theta)
{
    if (mdp.discount == 1.0) {
        Expected<FiniteHorizonSolution> fh = finite_horizon_optimal(mdp, theta, mdp.horizon, 1.0);
        if (!fh)
            return fh.status();
        ValueFunction out;
        out.V = fh->V.col(mdp.horizon);
        out.Q = fh->Q.col(mdp.horizon - 1);
        out.policy = fh->policy[mdp.horizon - 1];
        out.iterations = mdp.horizon;
        return out;
    }
    Expected<ValueFunction> vi = value_iteration(mdp, theta, 1e-8, 1000000);
    if (!vi)
        return vi;
    ValueFunction out = std::move(*vi);
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    Policy pi = out.policy;
    // Policy iteration from the value-iteration policy: switch an action only
    // on a strict improvement, so ties cannot make it cycle.
    for (int it = 1; it <= 1000; ++it) {
        Expected<Eigen::VectorXd> V = evaluate_policy(mdp, theta, pi);
        if (!V)
            return V.status();
        Eigen::VectorXd Q = rbar + mdp.discount * (mdp.P * *V);
        bool changed = false;
        for (int s = 0; s < mdp.num_states; ++s) {
            if (pi[s] < 0)
                continue;
            double cur = Q(mdp.row_of(s, pi[s]));
            double tol = kTieTolerance * (1.0 + std::fabs(cur));
            int best_r = -1;
            double best = cur + tol;
            for (int r = mdp.state_row_begin[s]; r < mdp.state_row_begin[s + 1]; ++r)
                if (Q(r) > best) {
                    best = Q(r);
                    best_r = r;
                }
            if (best_r >= 0) {
                pi[s] = mdp.row_action[best_r];
                changed = true;
            }
        }
        out.iterations = it;
        if (!changed) {
            // Canonical tie-breaking on the exact values.
            out.policy = greedy(mdp, Q, nullptr);
            Expected<Eigen::VectorXd> Vf = evaluate_policy(mdp, theta, out.policy);
            if (!Vf)
                return Vf.status();
            out.V = std::move(*Vf);
            out.Q = rbar + mdp.discount * (mdp.P * out.V);
            out.residual = 0.0;
            return out;
        }
    }
    return Status::error(ErrorCode::kNumerical, "policy iteration did not converge");
}

Expected<std::vector<int8_t>> policy_table(const TabularMdp &mdp, const Policy &policy)
{
    if (static_cast<int>(policy.size()) != mdp.num_states)
        return Status::invalid("policy must have one entry per state");
    if (mdp.num_actions > 127)
        return Status::invalid("policy tables hold at most 127 actions");
    std::vector<int8_t> t(policy.size());
    for (size_t s = 0; s < policy.size(); ++s) {
        if (policy[s] < -1 || policy[s] >= mdp.num_actions)
            return Status::invalid("policy action out of range in state " + std::to_string(s));
        t[s] = static_cast<int8_t>(policy[s]);
    }
    return t;
}

namespace {

// V(s) = log sum_{r in s} exp Q(r); log_pi(r) = Q(r) - V(s). Absorbing states keep 0.
// One vector exp over all rows and one vector log over all states (vecmath);
// @p e (rows) and @p acc (S) are scratch.
void soft_max_rows(const TabularMdp &mdp, const Eigen::VectorXd &Q, Eigen::Ref<Eigen::VectorXd> V,
                   Eigen::Ref<Eigen::VectorXd> log_pi, Eigen::VectorXd &e, Eigen::VectorXd &acc)
{
    const int S = mdp.num_states, R = mdp.num_rows();
    const int *rb = mdp.state_row_begin.data();
    e.resize(R);
    acc.resize(S);
    for (int s = 0; s < S; ++s) {
        const int b = rb[s], en = rb[s + 1];
        if (b == en) {
            V(s) = 0.0;
            acc(s) = 1.0;
            continue;
        }
        double m = Q(b);
        for (int r = b + 1; r < en; ++r)
            m = std::max(m, Q(r));
        V(s) = m;
        for (int r = b; r < en; ++r)
            log_pi(r) = Q(r) - m;
    }
    vecmath::exp(log_pi.data(), e.data(), R);
    for (int s = 0; s < S; ++s) {
        const int b = rb[s], en = rb[s + 1];
        if (b == en)
            continue;
        double a = 0.0;
        for (int r = b; r < en; ++r)
            a += e(r);
        acc(s) = a;
    }
    vecmath::log(acc.data(), acc.data(), S);
    for (int s = 0; s < S; ++s) {
        const int b = rb[s], en = rb[s + 1];
        if (b == en)
            continue;
        const double la = acc(s);
        V(s) += la;
        for (int r = b; r < en; ++r)
            log_pi(r) -= la;
    }
}

} // namespace

Expected<SoftValueResult> soft_value_iteration(const TabularMdp &mdp, const Eigen::VectorXd &theta,
                                               int steps, double discount)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (steps <= 0)
        return Status::invalid("soft value iteration needs at least one step");
    if (!(discount > 0.0 && discount <= 1.0))
        return Status::invalid("finite-horizon discount must be in (0, 1]");
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    SoftValueResult out;
    out.V.setZero(mdp.num_states, steps + 1);
    out.log_policy.setZero(mdp.num_rows(), steps);
    Eigen::VectorXd Q(mdp.num_rows()), e, acc;
    for (int t = steps - 1; t >= 0; --t) {
        Q.noalias() = rbar + discount * (mdp.P * out.V.col(t + 1));
        soft_max_rows(mdp, Q, out.V.col(t), out.log_policy.col(t), e, acc);
    }
    if (!out.V.allFinite())
        return Status::error(ErrorCode::kNumerical, "soft value iteration overflowed");
    out.iterations = steps;
    return out;
}

Expected<SoftValueResult> soft_value_iteration_discounted(const TabularMdp &mdp,
                                                          const Eigen::VectorXd &theta,
                                                          double tolerance, int max_iterations)
{
    Status st = check_theta(mdp, theta);
    if (!st)
        return st;
    if (!(st = check_discounted(mdp)))
        return st;
    const Eigen::VectorXd rbar = row_rewards(mdp, theta);
    SoftValueResult out;
    out.V.setZero(mdp.num_states, 1);
    out.log_policy.setZero(mdp.num_rows(), 1);
    Eigen::VectorXd Q(mdp.num_rows()), Vn(mdp.num_states), e, acc;
    for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
        Q.noalias() = rbar + mdp.discount * (mdp.P * out.V.col(0));
        soft_max_rows(mdp, Q, Vn, out.log_policy.col(0), e, acc);
        out.residual = (Vn - out.V.col(0)).lpNorm<Eigen::Infinity>();
        out.V.col(0) = Vn;
        if (!std::isfinite(out.residual))
            return Status::error(ErrorCode::kNumerical, "soft value iteration diverged");
        if (out.residual < tolerance)
            return out;
    }
    return Status::error(ErrorCode::kNumerical, "soft value iteration did not converge");
}

Expected<Visitation> forward_visitation(const TabularMdp &mdp, const Eigen::MatrixXd &log_policy,
                                        const Eigen::VectorXd &start, int steps)
{
    if (log_policy.rows() != mdp.num_rows() ||
        (log_policy.cols() != 1 && log_policy.cols() < steps))
        return Status::invalid("log_policy must be rows x 1 or rows x steps");
    if (start.size() != mdp.num_states || !start.allFinite())
        return Status::invalid("start must have one finite entry per state");
    if (steps <= 0)
        return Status::invalid("the forward pass needs at least one step");
    Visitation v;
    v.state.setZero(mdp.num_states);
    v.row.setZero(mdp.num_rows());
    Eigen::VectorXd d = start, x(mdp.num_rows()), dn(mdp.num_states);
    const Eigen::SparseMatrix<double, Eigen::ColMajor, int> pt = mdp.P; // built in about one step's time
    const int *t_outer = pt.outerIndexPtr(), *t_inner = pt.innerIndexPtr();
    const double *t_val = pt.valuePtr();
    for (int t = 0; t < steps; ++t) {
        int c = log_policy.cols() == 1 ? 0 : t;
        v.state += d;
        vecmath::exp(log_policy.col(c).data(), x.data(), mdp.num_rows());
        for (int r = 0; r < mdp.num_rows(); ++r)
            x(r) *= d(mdp.row_state[r]);
        v.row += x;
        // dn = P^T x as a gather over the transposed copy (a scatter would
        // chain the updates of one next state through memory).
        for (int s = 0; s < mdp.num_states; ++s) {
            double a = 0.0;
            for (int j = t_outer[s]; j < t_outer[s + 1]; ++j)
                a += t_val[j] * x(t_inner[j]);
            dn(s) = a;
        }
        for (int s = 0; s < mdp.num_states; ++s)
            if (mdp.state_row_begin[s] == mdp.state_row_begin[s + 1])
                dn(s) += d(s); // absorbing
        d.swap(dn);
    }
    v.features = mdp.expected_phi.transpose() * v.row;
    return v;
}

// ---------------------------------------------------------------------------

TrajectoryMaxEnt::TrajectoryMaxEnt(const TabularMdp &mdp) : mdp_(&mdp)
{
    nz_state_.resize(mdp.num_nonzeros());
    const int *outer = mdp.P.outerIndexPtr();
    for (int r = 0; r < mdp.num_rows(); ++r)
        for (int j = outer[r]; j < outer[r + 1]; ++j)
            nz_state_[j] = mdp.row_state[r];
}

Status TrajectoryMaxEnt::backward(const Eigen::VectorXd &theta, int max_steps)
{
    const TabularMdp &m = *mdp_;
    Status st = check_theta(m, theta);
    if (!st)
        return st;
    if (max_steps < 0)
        return Status::invalid("max_steps must be >= 0");
    max_steps_ = -1;
    theta_ = theta;
    const int S = m.num_states;
    const int *outer = m.P.outerIndexPtr();
    const int *inner = m.P.innerIndexPtr();
    const double *prob = m.P.valuePtr();
    weight_.noalias() = m.phi * theta;
    const int nnz = m.num_nonzeros();
    for (int j = 0; j < nnz; ++j)
        weight_(j) = prob[j] * std::exp(weight_(j));
    if (!weight_.allFinite())
        return Status::error(ErrorCode::kNumerical, "exp(theta . phi) overflows: theta too large");
    if (scaled_w_.rows() != S || scaled_w_.cols() != max_steps + 1)
        scaled_w_.resize(S, max_steps + 1);
    log_scale_.resize(max_steps + 1);
    scaled_w_.col(0).setOnes();
    log_scale_(0) = 0.0;
    const double *w = weight_.data();
    for (int k = 1; k <= max_steps; ++k) {
        const double *prev = scaled_w_.col(k - 1).data();
        double *cur = scaled_w_.col(k).data();
        double mx = 0.0;
        for (int s = 0; s < S; ++s) {
            int rb = m.state_row_begin[s], re = m.state_row_begin[s + 1];
            double acc;
            if (rb == re) {
                acc = prev[s]; // absorbing, zero reward
            } else {
                acc = 0.0;
                for (int j = outer[rb]; j < outer[re]; ++j)
                    acc += w[j] * prev[inner[j]];
            }
            cur[s] = acc;
            mx = std::max(mx, acc);
        }
        if (!(mx > 0.0) || !std::isfinite(mx))
            return Status::error(ErrorCode::kNumerical, "partition function under- or overflowed");
        double inv = 1.0 / mx;
        for (int s = 0; s < S; ++s)
            cur[s] *= inv;
        log_scale_(k) = log_scale_(k - 1) + std::log(mx);
    }
    max_steps_ = max_steps;
    return Status::ok();
}

double TrajectoryMaxEnt::log_partition(int s, int steps) const
{
    if (steps < 0 || steps > max_steps_ || s < 0 || s >= mdp_->num_states)
        return std::numeric_limits<double>::quiet_NaN();
    double z = scaled_w_(s, steps);
    return z > 0.0 ? std::log(z) + log_scale_(steps) : kNegInf;
}

double TrajectoryMaxEnt::log_likelihood(const Eigen::VectorXd &features, int start_state,
                                        int steps) const
{
    return theta_.dot(features) - log_partition(start_state, steps);
}

Eigen::VectorXd TrajectoryMaxEnt::expected_features(const Eigen::VectorXd &start_weights, int steps,
                                                    Eigen::VectorXd *nonzero_counts)
{
    const TabularMdp &m = *mdp_;
    const int S = m.num_states;
    if (steps < 0 || steps > max_steps_ || start_weights.size() != S)
        return Eigen::VectorXd::Constant(m.num_features, std::numeric_limits<double>::quiet_NaN());
    const int *outer = m.P.outerIndexPtr();
    const int *inner = m.P.innerIndexPtr();
    const double *w = weight_.data();
    occupancy_.setZero(m.num_nonzeros());
    d_ = start_weights;
    d_next_.resize(S);
    u_.resize(S);
    double *occ = occupancy_.data();
    for (int t = 0; t < steps; ++t) {
        const int k = steps - t;
        const double ratio = std::exp(log_scale_(k - 1) - log_scale_(k));
        const double *wk = scaled_w_.col(k).data();
        const double *wk1 = scaled_w_.col(k - 1).data();
        d_next_.setZero();
        double *dn = d_next_.data();
        for (int s = 0; s < S; ++s) {
            double ds = d_(s);
            if (ds == 0.0)
                continue;
            int rb = m.state_row_begin[s], re = m.state_row_begin[s + 1];
            if (rb == re) {
                dn[s] += ds;
                continue;
            }
            if (!(wk[s] > 0.0))
                continue; // no trajectory of k steps leaves s: it carries no mass
            double u = ds * ratio / wk[s];
            for (int j = outer[rb]; j < outer[re]; ++j) {
                double x = u * w[j] * wk1[inner[j]];
                occ[j] += x;
                dn[inner[j]] += x;
            }
        }
        d_.swap(d_next_);
    }
    if (nonzero_counts)
        *nonzero_counts = occupancy_;
    return m.phi.transpose() * occupancy_;
}

} // namespace memtirl::learner
