// MCE likelihood and its reverse-mode gradient.
#include "memtirl/learner/causal_maxent.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "memtirl/learner/solvers.hpp"
#include "vecmath.hpp"

namespace memtirl::learner {

CausalMaxEnt::CausalMaxEnt(const TabularMdp &mdp, double discount) : mdp_(&mdp), discount_(discount)
{
    pt_ = mdp.P; // column-major: column s' lists the rows reaching s', ascending
    pt_.makeCompressed();
}

Status CausalMaxEnt::prepare(const std::vector<Trajectory> &demos)
{
    if (!(discount_ > 0.0 && discount_ <= 1.0))
        return Status::invalid("causal MaxEnt: discount must be in (0, 1]");
    Status st = validate_trajectories(*mdp_, demos);
    if (!st)
        return st;
    steps_.clear();
    rows_.clear();
    max_steps_ = 0;
    for (const Trajectory &t : demos) {
        steps_.push_back(t.steps());
        max_steps_ = std::max(max_steps_, t.steps());
        std::vector<int> r(t.steps());
        for (int q = 0; q < t.steps(); ++q)
            r[q] = mdp_->row_of(t.states[q], t.actions[q]);
        rows_.push_back(std::move(r));
    }
    index_cells();
    multi_states_.clear();
    for (int s = 0; s < mdp_->num_states; ++s)
        if (mdp_->state_row_begin[s + 1] - mdp_->state_row_begin[s] >= 2)
            multi_states_.push_back(s);
    return Status::ok();
}

void CausalMaxEnt::index_cells()
{
    const int K = max_steps_;
    // Cells (k, row) as one key k * R + row, sorted and made unique.
    const long R = mdp_->num_rows();
    std::vector<long> keys;
    for (size_t i = 0; i < rows_.size(); ++i)
        for (int t = 0; t < steps_[i]; ++t)
            keys.push_back((steps_[i] - t) * R + rows_[i][t]);
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    cell_begin_.assign(K + 2, 0);
    cell_row_.resize(keys.size());
    for (size_t u = 0; u < keys.size(); ++u) {
        cell_row_[u] = static_cast<int>(keys[u] % R);
        ++cell_begin_[keys[u] / R + 1];
    }
    for (int k = 0; k <= K; ++k)
        cell_begin_[k + 1] += cell_begin_[k];
    cell_of_.assign(rows_.size(), std::vector<int>());
    for (size_t i = 0; i < rows_.size(); ++i) {
        cell_of_[i].resize(steps_[i]);
        for (int t = 0; t < steps_[i]; ++t) {
            long key = (steps_[i] - t) * R + rows_[i][t];
            cell_of_[i][t] = static_cast<int>(std::lower_bound(keys.begin(), keys.end(), key) - keys.begin());
        }
    }
    cell_count_.assign(keys.size(), 0.0);
}

Status CausalMaxEnt::backward(const Eigen::VectorXd &theta)
{
    const TabularMdp &m = *mdp_;
    Status st = check_theta(m, theta);
    if (!st)
        return st;
    if (max_steps_ <= 0)
        return Status::invalid("causal MaxEnt: prepare() demonstrations first");
    const int R = m.num_rows(), S = m.num_states, K = max_steps_;
    const Eigen::VectorXd rbar = row_rewards(m, theta);
    log_pi_.resize(R, K + 1);
    pi_.resize(R, K + 1);
    log_pi_.col(0).setZero();
    pi_.col(0).setOnes();
    const int *rb = m.state_row_begin.data();
    const int *outer = m.P.outerIndexPtr(), *inner = m.P.innerIndexPtr();
    const double *val = m.P.valuePtr();
    const int M = static_cast<int>(multi_states_.size());
    Eigen::VectorXd V = Eigen::VectorXd::Zero(S);
    q_.resize(R);
    mx_.resize(M);
    acc_.resize(M);
    la_.resize(M);
    for (int k = 1; k <= K; ++k) {
        // Q = rbar + gamma P V, summed like Eigen's product (bit-identical)
        // without its per-call overhead.
        for (int r = 0; r < R; ++r) {
            double a = 0.0;
            for (int j = outer[r]; j < outer[r + 1]; ++j)
                a += discount_ * val[j] * V(inner[j]);
            q_(r) = rbar(r) + a;
        }
        double *lp = log_pi_.col(k).data(), *p = pi_.col(k).data();
        // A state with one row chooses it surely: pi = 1, log pi = 0, V = Q,
        // no exp or log needed. The others: shift by the row maximum, one
        // vector exp over all rows, one vector log of the per-state sums.
        for (int s = 0; s < S; ++s) {
            const int b = rb[s], e = rb[s + 1];
            if (e - b == 1) {
                V(s) = q_(b);
                lp[b] = 0.0;
            } else if (e == b) {
                V(s) = 0.0; // no rows: absorbing, 0
            }
        }
        for (int j = 0; j < M; ++j) {
            const int s = multi_states_[j], b = rb[s], e = rb[s + 1];
            double mx = q_(b);
            for (int r = b + 1; r < e; ++r)
                mx = std::max(mx, q_(r));
            for (int r = b; r < e; ++r)
                lp[r] = q_(r) - mx;
            mx_(j) = mx;
        }
        vecmath::exp(lp, p, R);
        for (int j = 0; j < M; ++j) {
            const int s = multi_states_[j];
            double a = 0.0;
            for (int r = rb[s]; r < rb[s + 1]; ++r)
                a += p[r];
            acc_(j) = a;
        }
        vecmath::log(acc_.data(), la_.data(), M);
        for (int j = 0; j < M; ++j) {
            const int s = multi_states_[j];
            const double la = la_(j), inv = 1.0 / acc_(j);
            V(s) = mx_(j) + la;
            for (int r = rb[s]; r < rb[s + 1]; ++r) {
                lp[r] -= la;
                p[r] *= inv;
            }
        }
    }
    // x * 0 is NaN exactly for inf and NaN; the vectorised sum keeps it.
    if (!std::isfinite((log_pi_.array() * 0.0).sum()) || !V.allFinite())
        return Status::error(ErrorCode::kNumerical, "causal MaxEnt: soft values overflowed");
    return Status::ok();
}

Eigen::VectorXd CausalMaxEnt::log_likelihoods() const
{
    Eigen::VectorXd ll(num_demos());
    for (int i = 0; i < num_demos(); ++i) {
        double acc = 0.0;
        for (int t = 0; t < steps_[i]; ++t)
            acc += log_pi_(rows_[i][t], steps_[i] - t);
        ll(i) = acc;
    }
    return ll;
}

Eigen::VectorXd CausalMaxEnt::gradient(const Eigen::VectorXd &w)
{
    std::fill(cell_count_.begin(), cell_count_.end(), 0.0);
    for (int i = 0; i < num_demos(); ++i)
        if (w(i) != 0.0)
            for (int t = 0; t < steps_[i]; ++t)
                cell_count_[cell_of_[i][t]] += w(i);
    return reverse_pass();
}

Eigen::VectorXd CausalMaxEnt::gradient_per_step(const std::vector<Eigen::VectorXd> &w)
{
    std::fill(cell_count_.begin(), cell_count_.end(), 0.0);
    for (int i = 0; i < num_demos() && i < static_cast<int>(w.size()); ++i)
        for (int t = 0; t < steps_[i] && t < w[i].size(); ++t)
            cell_count_[cell_of_[i][t]] += w[i](t);
    return reverse_pass();
}

Eigen::VectorXd CausalMaxEnt::step_log_policy(int i) const
{
    Eigen::VectorXd out(steps_[i]);
    for (int t = 0; t < steps_[i]; ++t)
        out(t) = log_pi_(rows_[i][t], steps_[i] - t);
    return out;
}

Eigen::VectorXd CausalMaxEnt::reverse_pass()
{
    const TabularMdp &m = *mdp_;
    const int R = m.num_rows(), S = m.num_states, K = max_steps_;
    // Reverse mode, from the most steps-to-go (earliest use) down:
    // dL/dQ^k(r) = c^k(r) - pi^k(r) (c^k(s_r) - dL/dV^k(s_r)),
    // dL/dV^{k-1}(s') = gamma sum_r dL/dQ^k(r) P(s'|r).
    // c^k is nonzero only on the demonstrations' cells; the sums run in the
    // order of a dense table's (rows ascending), so the result is the same.
    adj_v_.setZero(S);
    state_count_.setZero(S);
    adj_q_.resize(R);
    total_.setZero(R);
    const int *rs = m.row_state.data();
    const int *t_outer = pt_.outerIndexPtr(), *t_inner = pt_.innerIndexPtr();
    const double *t_val = pt_.valuePtr();
    for (int k = K; k >= 1; --k) {
        const int cb = cell_begin_[k], ce = cell_begin_[k + 1];
        for (int u = cb; u < ce; ++u)
            state_count_(rs[cell_row_[u]]) += cell_count_[u];
        const double *p = pi_.col(k).data();
        for (int r = 0; r < R; ++r)
            adj_q_(r) = p[r] * (adj_v_(rs[r]) - state_count_(rs[r]));
        for (int u = cb; u < ce; ++u) {
            const int r = cell_row_[u];
            adj_q_(r) = cell_count_[u] - p[r] * (state_count_(rs[r]) - adj_v_(rs[r]));
        }
        for (int u = cb; u < ce; ++u)
            state_count_(rs[cell_row_[u]]) = 0.0;
        total_ += adj_q_;
        // P^T adj_q as a gather over the transposed copy: scattering into
        // adj_v would chain every update to one state through the store.
        for (int s = 0; s < S; ++s) {
            double a = 0.0;
            for (int j = t_outer[s]; j < t_outer[s + 1]; ++j)
                a += t_val[j] * adj_q_(t_inner[j]);
            adj_v_(s) = discount_ * a;
        }
    }
    return m.expected_phi.transpose() * total_;
}

} // namespace memtirl::learner
