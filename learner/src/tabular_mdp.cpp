// TabularMdp: construction from the exported format and validation.
#include "memtirl/learner/tabular_mdp.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

extern "C" {
#include "memtirl/mdp_file.h"
#include "memtirl/onion_mdp.h"
}

namespace memtirl::learner {

int TabularMdp::row_of(int s, int a) const
{
    if (s < 0 || s >= num_states)
        return -1;
    for (int r = state_row_begin[s]; r < state_row_begin[s + 1]; ++r)
        if (row_action[r] == a)
            return r;
    return -1;
}

int TabularMdp::nonzero_of(int r, int s_next) const
{
    if (r < 0 || r >= num_rows())
        return -1;
    const int *outer = P.outerIndexPtr();
    const int *inner = P.innerIndexPtr();
    const int *end = inner + outer[r + 1];
    const int *it = std::lower_bound(inner + outer[r], end, s_next);
    return (it != end && *it == s_next) ? static_cast<int>(it - inner) : -1;
}

static std::string at_row(int r) { return "row " + std::to_string(r) + ": "; }

Status TabularMdp::validate() const
{
    if (num_states <= 0 || num_actions <= 0 || num_features <= 0)
        return Status::invalid("MDP needs at least one state, action and feature");
    // Discount 1 means a finite horizon of `horizon` steps (undiscounted sums).
    if (!(discount >= 0.0 && discount <= 1.0))
        return Status::invalid("discount must be in [0, 1], got " + std::to_string(discount));
    if (horizon <= 0)
        return Status::invalid("horizon must be positive");
    if (static_cast<int>(state_row_begin.size()) != num_states + 1 || state_row_begin[0] != 0)
        return Status::invalid("state_row_begin must have S+1 entries starting at 0");
    const int rows = num_rows();
    if (static_cast<int>(row_action.size()) != rows || state_row_begin[num_states] != rows)
        return Status::invalid("row arrays disagree with state_row_begin");
    for (int s = 0; s < num_states; ++s) {
        if (state_row_begin[s + 1] < state_row_begin[s])
            return Status::invalid("state_row_begin must not decrease");
        int prev = -1;
        for (int r = state_row_begin[s]; r < state_row_begin[s + 1]; ++r) {
            if (row_state[r] != s)
                return Status::invalid(at_row(r) + "state does not match its range");
            if (row_action[r] < 0 || row_action[r] >= num_actions || row_action[r] <= prev)
                return Status::invalid(at_row(r) + "actions out of range or not increasing");
            prev = row_action[r];
        }
    }
    if (P.rows() != rows || P.cols() != num_states || !P.isCompressed())
        return Status::invalid("P must be a compressed rows x S matrix");
    if (phi.rows() != P.nonZeros() || phi.cols() != num_features)
        return Status::invalid("phi must be nnz(P) x K");
    if (expected_phi.rows() != rows || expected_phi.cols() != num_features)
        return Status::invalid("expected_phi must be rows x K");
    if (!phi.allFinite() || !expected_phi.allFinite())
        return Status::invalid("features must be finite");
    const int *outer = P.outerIndexPtr();
    const int *inner = P.innerIndexPtr();
    const double *val = P.valuePtr();
    for (int r = 0; r < rows; ++r) {
        if (outer[r + 1] <= outer[r])
            return Status::invalid(at_row(r) + "no outcomes");
        double total = 0.0;
        for (int j = outer[r]; j < outer[r + 1]; ++j) {
            if (inner[j] < 0 || inner[j] >= num_states)
                return Status::invalid(at_row(r) + "next state out of range");
            if (j > outer[r] && inner[j] <= inner[j - 1])
                return Status::invalid(at_row(r) + "next states not strictly increasing");
            if (!(val[j] > 0.0 && val[j] <= 1.0))
                return Status::invalid(at_row(r) + "probability not in (0, 1]");
            total += val[j];
        }
        if (std::fabs(total - 1.0) > 1e-9)
            return Status::invalid(at_row(r) + "probabilities sum to " + std::to_string(total));
    }
    if (start.size() != num_states || !start.allFinite() || start.minCoeff() < 0.0 ||
        std::fabs(start.sum() - 1.0) > 1e-9)
        return Status::invalid("start must be a distribution over the S states");
    return Status::ok();
}

Expected<TabularMdp> mdp_from_file(const mdp_file &f)
{
    if (f.num_states <= 0 || f.num_actions <= 0 || f.num_features <= 0)
        return Status::invalid("MDP file: needs at least one state, action and feature");
    if (f.num_rows < 0 || f.num_outcomes < 0 || !f.start || (f.num_rows > 0 && !f.rows))
        return Status::invalid("MDP file: missing arrays");
    TabularMdp m;
    m.num_states = f.num_states;
    m.num_actions = f.num_actions;
    m.num_features = f.num_features;
    m.discount = f.discount;
    m.horizon = f.horizon;
    const int S = f.num_states, K = f.num_features, R = f.num_rows;
    m.state_row_begin.assign(S + 1, 0);
    m.row_state.resize(R);
    m.row_action.resize(R);
    // Count nonzeros first so P can be built directly in compressed form,
    // keeping phi aligned with P's storage order.
    long nnz = 0;
    for (int r = 0; r < R; ++r) {
        const mdp_file_row_t &row = f.rows[r];
        if (row.state < 0 || row.state >= S || row.action < 0 || row.action >= f.num_actions)
            return Status::invalid("MDP file: " + at_row(r) + "state or action out of range");
        if (r > 0 && (row.state < f.rows[r - 1].state ||
                      (row.state == f.rows[r - 1].state && row.action <= f.rows[r - 1].action)))
            return Status::invalid("MDP file: rows must be sorted by state then action");
        if (row.num_outcomes <= 0 || row.first_outcome < 0 ||
            (long)row.first_outcome + row.num_outcomes > f.num_outcomes)
            return Status::invalid("MDP file: " + at_row(r) + "outcome range out of bounds");
        m.row_state[r] = row.state;
        m.row_action[r] = row.action;
        m.state_row_begin[row.state + 1]++;
        nnz += row.num_outcomes;
    }
    for (int s = 0; s < S; ++s)
        m.state_row_begin[s + 1] += m.state_row_begin[s];
    m.P.resize(R, S);
    m.P.resizeNonZeros(nnz);
    m.phi.resize(nnz, K);
    m.expected_phi.setZero(R, K);
    int *outer = m.P.outerIndexPtr();
    int *inner = m.P.innerIndexPtr();
    double *val = m.P.valuePtr();
    long j = 0;
    std::vector<int> order;
    for (int r = 0; r < R; ++r) {
        const mdp_file_row_t &row = f.rows[r];
        outer[r] = static_cast<int>(j);
        order.resize(row.num_outcomes);
        std::iota(order.begin(), order.end(), row.first_outcome);
        std::sort(order.begin(), order.end(),
                  [&](int x, int y) { return f.outcome_next[x] < f.outcome_next[y]; });
        for (size_t q = 0; q < order.size(); ++q) {
            int o = order[q];
            if (q > 0 && f.outcome_next[o] == f.outcome_next[order[q - 1]])
                return Status::invalid("MDP file: " + at_row(r) + "next state " +
                                       std::to_string(f.outcome_next[o]) + " appears twice");
            inner[j] = f.outcome_next[o];
            val[j] = f.outcome_prob[o];
            for (int k = 0; k < K; ++k)
                m.phi(j, k) = f.outcome_phi[(size_t)o * K + k];
            m.expected_phi.row(r) += val[j] * m.phi.row(j);
            ++j;
        }
    }
    outer[R] = static_cast<int>(j);
    m.start = Eigen::Map<const Eigen::VectorXd>(f.start, S);
    if (f.state_names)
        for (int s = 0; s < S; ++s)
            m.state_names.emplace_back(f.state_names[s] ? f.state_names[s] : "");
    if (f.action_names)
        for (int a = 0; a < f.num_actions; ++a)
            m.action_names.emplace_back(f.action_names[a] ? f.action_names[a] : "");
    if (f.feature_names)
        for (int k = 0; k < K; ++k)
            m.feature_names.emplace_back(f.feature_names[k] ? f.feature_names[k] : "");
    Status st = m.validate();
    if (!st)
        return Status::invalid("MDP file: " + st.message());
    return m;
}

Expected<TabularMdp> load_mdp(const std::string &path)
{
    mdp_file_t f;
    char err[512] = "";
    if (mdp_file_read(path.c_str(), &f, err, sizeof err) != 0)
        return Status::error(ErrorCode::kIo, err[0] ? err : ("cannot read MDP file " + path));
    Expected<TabularMdp> m = mdp_from_file(f);
    mdp_file_free(&f);
    if (!m)
        return Status::invalid(path + ": " + m.error());
    return m;
}

Expected<TabularMdp> onion_mdp(int start_mode, double discount, int horizon, const om_params_t *failures)
{
    double start[OM_NUM_STATES];
    if (om_start_distribution(start_mode, start) != 0)
        return Status::invalid("unknown start mode " + std::to_string(start_mode));
    mdp_file_t f;
    if (mdp_file_from_onion_with(&f, start, discount, horizon, failures) != 0)
        return Status::error(ErrorCode::kInternal, "cannot build the onion MDP (out of memory?)");
    Expected<TabularMdp> m = mdp_from_file(f);
    mdp_file_free(&f);
    return m;
}

Status set_start(TabularMdp &mdp, const Eigen::VectorXd &start)
{
    if (start.size() != mdp.num_states || !start.allFinite() || start.minCoeff() < 0.0 ||
        std::fabs(start.sum() - 1.0) > 1e-9)
        return Status::invalid("start must be a distribution over the " +
                               std::to_string(mdp.num_states) + " states");
    mdp.start = start;
    return Status::ok();
}

Status check_theta(const TabularMdp &mdp, const Eigen::VectorXd &theta)
{
    if (theta.size() != mdp.num_features)
        return Status::invalid("theta has " + std::to_string(theta.size()) +
                               " weights, the MDP has " + std::to_string(mdp.num_features) +
                               " features");
    if (!theta.allFinite())
        return Status::invalid("theta has a non-finite weight (NaN or inf)");
    return Status::ok();
}

} // namespace memtirl::learner
