#include "memtirl/learner/baselines/boltzmann.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/SparseCore>
#include <Eigen/UmfPackSupport>

namespace memtirl::learner::baselines {
namespace {

using ColMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// Policy iteration converges in a handful of steps on this model; the cap
// only guards against a pathological input.
constexpr int kMaxPolicyIterations = 500;

// Builds I - gamma * (policy-weighted P) over states. weight[r] is the
// probability of row r in its state (0 for rows the policy never takes).
ColMatrix evaluation_matrix(const TabularMdp &mdp, const Eigen::VectorXd &weight) {
    const double gamma = mdp.discount;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<size_t>(mdp.num_states + mdp.num_nonzeros()));
    for (int s = 0; s < mdp.num_states; ++s) {
        trip.emplace_back(s, s, 1.0);
        for (int r = mdp.state_row_begin[s]; r < mdp.state_row_begin[s + 1]; ++r) {
            const double w = weight[r];
            if (w == 0.0) continue;
            for (SparseRowMatrix::InnerIterator it(mdp.P, r); it; ++it)
                trip.emplace_back(s, it.col(), -gamma * w * it.value());
        }
    }
    ColMatrix m(mdp.num_states, mdp.num_states);
    m.setFromTriplets(trip.begin(), trip.end());
    m.makeCompressed();
    return m;
}

// sum over the rows of each state of weight[r] * x.row(r).
Eigen::MatrixXd state_sum(const TabularMdp &mdp, const Eigen::VectorXd &weight,
                          const Eigen::MatrixXd &x) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(mdp.num_states, x.cols());
    for (int s = 0; s < mdp.num_states; ++s)
        for (int r = mdp.state_row_begin[s]; r < mdp.state_row_begin[s + 1]; ++r)
            if (weight[r] != 0.0) out.row(s) += weight[r] * x.row(r);
    return out;
}

// log pi = beta q - log sum exp over each state's rows; also the greedy row.
void boltzmann_policy(const TabularMdp &mdp, const Eigen::VectorXd &q, double beta,
                      Eigen::VectorXd &log_pi, Eigen::VectorXd *soft_v) {
    log_pi.resize(mdp.num_rows());
    for (int s = 0; s < mdp.num_states; ++s) {
        const int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
        if (b == e) {
            if (soft_v) (*soft_v)[s] = 0.0;
            continue;
        }
        const double m = q.segment(b, e - b).maxCoeff();
        double sum = 0.0;
        for (int r = b; r < e; ++r) sum += std::exp(beta * (q[r] - m));
        const double lse = beta * m + std::log(sum);
        for (int r = b; r < e; ++r) log_pi[r] = beta * q[r] - lse;
        if (soft_v) (*soft_v)[s] = lse / beta;
    }
}

// Greedy rows of q; keeps the previous choice unless another row is better by
// more than a relative 1e-12, so policy iteration cannot cycle on ties.
bool improve_greedy(const TabularMdp &mdp, const Eigen::VectorXd &q, std::vector<int> &greedy) {
    bool changed = false;
    for (int s = 0; s < mdp.num_states; ++s) {
        const int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
        if (b == e) {
            greedy[s] = -1;
            continue;
        }
        int best = greedy[s] >= b && greedy[s] < e ? greedy[s] : b;
        for (int r = b; r < e; ++r) {
            const double tol = 1e-12 * std::max(1.0, std::abs(q[best]));
            if (q[r] > q[best] + tol) best = r;
        }
        if (best != greedy[s]) {
            greedy[s] = best;
            changed = true;
        }
    }
    return changed;
}

// Discount 1 with a horizon H: the time-varying Boltzmann policy by backward
// induction, V_0 = 0, Q_k = R + P V_{k-1}, V_k the soft or hard backup of Q_k.
// Everything is stored time-expanded, column (k - 1) * rows + r for k steps
// to go, so counts * log_pi and weights^T * dlog_pi keep their meaning with
// the counts of row_counts (which uses the same layout for discount 1).
Status solve_finite_horizon(const TabularMdp &mdp, const Eigen::VectorXd &theta, double beta, Backup backup,
                            bool gradient, BoltzmannSolution &out) {
    const int S = mdp.num_states, rows = mdp.num_rows(), H = mdp.horizon, K = mdp.num_features;
    const Eigen::VectorXd R = mdp.expected_phi * theta;
    out.q.resize(static_cast<Eigen::Index>(H) * rows);
    out.log_pi.resize(static_cast<Eigen::Index>(H) * rows);
    if (gradient) {
        out.dq.resize(static_cast<Eigen::Index>(H) * rows, K);
        out.dlog_pi.resize(static_cast<Eigen::Index>(H) * rows, K);
    } else {
        out.dq.resize(0, 0);
        out.dlog_pi.resize(0, 0);
    }
    out.greedy.assign(static_cast<size_t>(S), -1);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(S), log_pi(rows), soft_v(S);
    Eigen::MatrixXd dv = Eigen::MatrixXd::Zero(gradient ? S : 0, K), dq;
    for (int k = 1; k <= H; ++k) {
        const Eigen::VectorXd q = R + mdp.P * v;
        boltzmann_policy(mdp, q, beta, log_pi, &soft_v);
        if (!q.allFinite() || !log_pi.allFinite())
            return Status::error(ErrorCode::kNumerical, "finite-horizon backup gave non-finite values");
        for (int s = 0; s < S; ++s) {
            const int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
            int best = b < e ? b : -1;
            for (int r = b; r < e; ++r)
                if (q[r] > q[best] + 1e-12 * std::max(1.0, std::abs(q[best]))) best = r;
            out.greedy[static_cast<size_t>(s)] = best;
            v[s] = best < 0 ? 0.0 : backup == Backup::kSoft ? soft_v[s] : q[best];
        }
        const Eigen::Index at = static_cast<Eigen::Index>(k - 1) * rows;
        out.q.segment(at, rows) = q;
        out.log_pi.segment(at, rows) = log_pi;
        if (!gradient) continue;
        dq = mdp.expected_phi + mdp.P * dv;
        const Eigen::VectorXd pi = log_pi.array().exp();
        const Eigen::MatrixXd mean_dq = state_sum(mdp, pi, dq);
        for (int r = 0; r < rows; ++r)
            out.dlog_pi.row(at + r) = beta * (dq.row(r) - mean_dq.row(mdp.row_state[r]));
        out.dq.middleRows(at, rows) = dq;
        if (backup == Backup::kSoft) {
            dv = mean_dq;
        } else {
            for (int s = 0; s < S; ++s) {
                const int g = out.greedy[static_cast<size_t>(s)];
                if (g < 0) dv.row(s).setZero();
                else dv.row(s) = dq.row(g);
            }
        }
    }
    out.v = v;
    out.iterations = H;
    return Status::ok();
}

/** The policy weights policy iteration starts from: @p out's (warm) when it
 * fits the MDP, else uniform (kSoft) or greedy on the immediate reward. */
Eigen::VectorXd start_weight(const TabularMdp &mdp, const Eigen::VectorXd &R, Backup backup,
                             BoltzmannSolution &out) {
    const int S = mdp.num_states, rows = mdp.num_rows();
    const bool warm = out.q.size() == rows && out.log_pi.size() == rows &&
                      static_cast<int>(out.greedy.size()) == S;
    Eigen::VectorXd weight(rows);
    if (backup == Backup::kSoft) {
        if (warm) {
            weight = out.log_pi.array().exp();
        } else {
            for (int s = 0; s < S; ++s) {
                const int b = mdp.state_row_begin[s], e = mdp.state_row_begin[s + 1];
                for (int r = b; r < e; ++r) weight[r] = 1.0 / (e - b);
            }
        }
    } else {
        if (!warm) out.greedy.assign(static_cast<size_t>(S), -1);
        if (!warm) improve_greedy(mdp, R, out.greedy); // myopic start
        weight.setZero();
        for (int s = 0; s < S; ++s)
            if (out.greedy[s] >= 0) weight[out.greedy[s]] = 1.0;
    }
    if (static_cast<int>(out.greedy.size()) != S) out.greedy.assign(static_cast<size_t>(S), -1);
    return weight;
}

/** Right-hand side of policy evaluation under @p weight; with @p entropy the
 * evaluated stochastic policy's entropy bonus, in reward units. */
Eigen::VectorXd evaluation_rhs(const TabularMdp &mdp, const Eigen::VectorXd &weight, const Eigen::VectorXd &R,
                               double beta, bool entropy) {
    Eigen::VectorXd b = state_sum(mdp, weight, R);
    if (entropy)
        for (int s = 0; s < mdp.num_states; ++s)
            for (int r = mdp.state_row_begin[s]; r < mdp.state_row_begin[s + 1]; ++r)
                if (weight[r] > 0.0) b[s] -= weight[r] * std::log(weight[r]) / beta;
    return b;
}

/** dQ/dtheta and dlog pi/dtheta from @p lu, the factorisation of the policy
 * (@p weight) that defines dV; out.log_pi must be set. */
Status derivatives(const TabularMdp &mdp, Eigen::UmfPackLU<ColMatrix> &lu, const Eigen::VectorXd &weight,
                   double beta, BoltzmannSolution &out) {
    const int rows = mdp.num_rows();
    const Eigen::MatrixXd rhs = state_sum(mdp, weight, mdp.expected_phi);
    const Eigen::MatrixXd dv = lu.solve(rhs);
    if (!dv.allFinite())
        return Status::error(ErrorCode::kNumerical, "derivative solve gave non-finite values");
    out.dq = mdp.expected_phi + mdp.discount * (mdp.P * dv);
    const Eigen::VectorXd pi = out.log_pi.array().exp();
    const Eigen::MatrixXd mean_dq = state_sum(mdp, pi, out.dq);
    out.dlog_pi.resize(rows, mdp.num_features);
    for (int r = 0; r < rows; ++r)
        out.dlog_pi.row(r) = beta * (out.dq.row(r) - mean_dq.row(mdp.row_state[r]));
    return Status::ok();
}

} // namespace

Status solve_boltzmann(const TabularMdp &mdp, const Eigen::VectorXd &theta, double beta,
                       Backup backup, bool gradient, BoltzmannSolution &out) {
    if (Status st = check_theta(mdp, theta); !st) return st;
    if (!(beta > 0.0) || !std::isfinite(beta))
        return Status::invalid("beta must be positive and finite, got " + std::to_string(beta));
    if (mdp.discount == 1.0) {
        if (mdp.horizon < 1)
            return Status::invalid("discount 1 needs a finite horizon (the MDP has none)");
        return solve_finite_horizon(mdp, theta, beta, backup, gradient, out);
    }
    if (!(mdp.discount > 0.0 && mdp.discount < 1.0))
        return Status::invalid("the Boltzmann solvers need a discount in (0, 1], got " +
                               std::to_string(mdp.discount));
    const int S = mdp.num_states, rows = mdp.num_rows();
    const double gamma = mdp.discount;
    const Eigen::VectorXd R = mdp.expected_phi * theta;

    Eigen::VectorXd weight = start_weight(mdp, R, backup, out);

    // UMFPACK's solve reads the matrix again, so it must outlive every solve.
    ColMatrix m;
    Eigen::UmfPackLU<ColMatrix> lu;
    Eigen::VectorXd v(S), q(rows), log_pi(rows), soft_v(S);
    bool converged = false;
    double last_residual = std::numeric_limits<double>::infinity();
    int it = 0;
    for (; it < kMaxPolicyIterations && !converged; ++it) {
        m = evaluation_matrix(mdp, weight);
        lu.compute(m);
        if (lu.info() != Eigen::Success)
            return Status::error(ErrorCode::kNumerical, "policy evaluation: sparse LU failed");
        v = lu.solve(evaluation_rhs(mdp, weight, R, beta, backup == Backup::kSoft));
        if (!v.allFinite())
            return Status::error(ErrorCode::kNumerical, "policy evaluation gave non-finite values");
        q = R + gamma * (mdp.P * v);
        if (backup == Backup::kSoft) {
            boltzmann_policy(mdp, q, beta, log_pi, &soft_v);
            const double residual = (soft_v - v).lpNorm<Eigen::Infinity>();
            const double scale = std::max(1.0, v.lpNorm<Eigen::Infinity>());
            // Newton converges quadratically, so a residual that stops falling
            // has reached the rounding floor of the sparse solve (which grows
            // with |V| and 1 / (1 - gamma)); accept it there.
            converged = residual <= 1e-12 * scale ||
                        (residual <= 1e-8 * scale && residual >= 0.5 * last_residual);
            last_residual = residual;
            weight = log_pi.array().exp();
        } else {
            converged = !improve_greedy(mdp, q, out.greedy);
            if (!converged) {
                weight.setZero();
                for (int s = 0; s < S; ++s)
                    if (out.greedy[s] >= 0) weight[out.greedy[s]] = 1.0;
            }
        }
    }
    if (!converged)
        return Status::error(ErrorCode::kNumerical,
                             "policy iteration did not converge in " +
                                 std::to_string(kMaxPolicyIterations) + " steps");
    if (backup == Backup::kSoft) {
        improve_greedy(mdp, q, out.greedy);
        // One more evaluation with the final policy makes v, q and the
        // derivative system consistent to machine precision.
        m = evaluation_matrix(mdp, weight);
        lu.compute(m);
        if (lu.info() != Eigen::Success)
            return Status::error(ErrorCode::kNumerical, "policy evaluation: sparse LU failed");
        v = lu.solve(evaluation_rhs(mdp, weight, R, beta, true));
        q = R + gamma * (mdp.P * v);
    }
    boltzmann_policy(mdp, q, beta, log_pi, nullptr);
    out.q = q;
    out.v = v;
    out.log_pi = log_pi;
    out.iterations = it;
    if (!gradient) {
        out.dq.resize(0, 0);
        out.dlog_pi.resize(0, 0);
        return Status::ok();
    }
    // lu still holds the factorisation of the policy that defines dV (the
    // Boltzmann policy for kSoft, the greedy one for kOptimal).
    return derivatives(mdp, lu, weight, beta, out);
}

Expected<Eigen::MatrixXd> row_counts(const TabularMdp &mdp, const std::vector<Trajectory> &demos) {
    if (Status st = validate_trajectories(mdp, demos); !st) return st;
    // Discount 1: one block of rows per number of steps to go (a demonstration
    // of T steps is at T - t steps to go at step t, as in the causal MaxEnt
    // likelihood), the layout of solve_finite_horizon.
    const bool finite = mdp.discount == 1.0;
    const int blocks = finite ? mdp.horizon : 1;
    Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(static_cast<int>(demos.size()),
                                                   static_cast<Eigen::Index>(blocks) * mdp.num_rows());
    for (size_t i = 0; i < demos.size(); ++i) {
        const Trajectory &y = demos[i];
        if (finite && y.steps() > mdp.horizon)
            return Status::invalid("demonstration " + std::to_string(i) + " has " + std::to_string(y.steps()) +
                                   " steps, more than the horizon " + std::to_string(mdp.horizon) +
                                   " of the discount-1 MDP");
        for (int t = 0; t < y.steps(); ++t) {
            const int r = mdp.row_of(y.states[static_cast<size_t>(t)], y.actions[static_cast<size_t>(t)]);
            if (r < 0) return Status::invalid("demonstration " + std::to_string(i) + " step " +
                                              std::to_string(t) + ": inadmissible action");
            const int block = finite ? y.steps() - t - 1 : 0;
            counts(static_cast<int>(i), static_cast<Eigen::Index>(block) * mdp.num_rows() + r) += 1.0;
        }
    }
    return counts;
}

Eigen::VectorXd demo_log_likelihoods(const Eigen::MatrixXd &counts, const BoltzmannSolution &sol) {
    return counts * sol.log_pi;
}

Random::Random(uint64_t seed) { om_rng_seed(&rng_, seed); }

double Random::uniform() { return om_rng_uniform(&rng_); }

double Random::normal() {
    if (have_spare_) {
        have_spare_ = false;
        return spare_;
    }
    double u1 = 0.0;
    do {
        u1 = uniform();
    } while (u1 <= 0.0);
    const double u2 = uniform();
    const double rad = std::sqrt(-2.0 * std::log(u1));
    const double ang = 2.0 * M_PI * u2;
    spare_ = rad * std::sin(ang);
    have_spare_ = true;
    return rad * std::cos(ang);
}

int Random::below(int n) { return static_cast<int>(om_rng_below(&rng_, static_cast<uint32_t>(n))); }

int Random::categorical(const Eigen::VectorXd &w) {
    return om_rng_categorical(&rng_, w.data(), static_cast<int>(w.size()));
}

double log_sum_exp(const Eigen::VectorXd &x) {
    if (x.size() == 0) return -std::numeric_limits<double>::infinity();
    const double m = x.maxCoeff();
    if (!std::isfinite(m)) return m;
    return m + std::log((x.array() - m).exp().sum());
}

} // namespace memtirl::learner::baselines
