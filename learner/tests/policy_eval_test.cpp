// Exact policy evaluation: the structure-chosen solver (LU or BiCGSTAB)
// against UMFPACK's LU, and optimal policies that are exactly optimal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "memtirl/learner/solvers.hpp"
#include "policy_eval.hpp"

using namespace memtirl::learner;
using memtirl::learner::detail::PolicySolveInfo;
using memtirl::learner::detail::PolicySolver;

namespace {

// S states x A actions, succ outcomes per pair drawn anywhere (window 0) or
// within +-window states; one feature per state-action-independent bucket.
TabularMdp random_mdp(int S, int A, int succ, int window, unsigned seed, double discount)
{
    std::mt19937 g(seed);
    TabularMdp m;
    m.num_states = S;
    m.num_actions = A;
    m.num_features = 4;
    m.discount = discount;
    const int R = S * A;
    m.state_row_begin.resize(S + 1);
    for (int s = 0; s <= S; ++s)
        m.state_row_begin[s] = s * A;
    std::vector<Eigen::Triplet<double>> trip;
    for (int r = 0; r < R; ++r) {
        m.row_state.push_back(r / A);
        m.row_action.push_back(r % A);
        std::vector<int> cols;
        while (static_cast<int>(cols.size()) < succ) {
            int c = window > 0 ? ((r / A + static_cast<int>(g() % (2 * window + 1)) - window) % S + S) % S
                               : static_cast<int>(g() % S);
            if (std::find(cols.begin(), cols.end(), c) == cols.end())
                cols.push_back(c);
        }
        std::sort(cols.begin(), cols.end());
        double w[16], tot = 0.0;
        for (int q = 0; q < succ; ++q)
            tot += (w[q] = 0.1 + (g() % 1000) / 1000.0);
        for (int q = 0; q < succ; ++q)
            trip.emplace_back(r, cols[q], w[q] / tot);
    }
    m.P.resize(R, S);
    m.P.setFromTriplets(trip.begin(), trip.end());
    m.P.makeCompressed();
    m.phi.resize(m.P.nonZeros(), 4);
    for (int j = 0; j < m.phi.rows(); ++j)
        for (int k = 0; k < 4; ++k)
            m.phi(j, k) = (g() % 4 == 0) ? 1.0 : 0.0;
    m.expected_phi.setZero(R, 4);
    for (int r = 0; r < R; ++r)
        for (int j = m.P.outerIndexPtr()[r]; j < m.P.outerIndexPtr()[r + 1]; ++j)
            m.expected_phi.row(r) += m.P.valuePtr()[j] * m.phi.row(j);
    m.start = Eigen::VectorXd::Constant(S, 1.0 / S);
    return m;
}

const Eigen::Vector4d kTheta(0.8, -0.5, 0.3, -1.1);

// I - gamma P_pi and r_pi, as evaluate_policy builds them.
void policy_system(const TabularMdp &m, const Policy &pi, Eigen::SparseMatrix<double> &A, Eigen::VectorXd &b)
{
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::VectorXd rbar = row_rewards(m, kTheta);
    b.setZero(m.num_states);
    for (int s = 0; s < m.num_states; ++s) {
        trip.emplace_back(s, s, 1.0);
        int r = m.row_of(s, pi[s]);
        b(s) = rbar(r);
        for (int j = m.P.outerIndexPtr()[r]; j < m.P.outerIndexPtr()[r + 1]; ++j)
            trip.emplace_back(s, m.P.innerIndexPtr()[j], -m.discount * m.P.valuePtr()[j]);
    }
    A.resize(m.num_states, m.num_states);
    A.setFromTriplets(trip.begin(), trip.end());
    A.makeCompressed();
}

Policy random_policy(const TabularMdp &m, unsigned seed)
{
    std::mt19937 g(seed);
    Policy pi(m.num_states);
    for (int &a : pi)
        a = static_cast<int>(g() % m.num_actions);
    return pi;
}

} // namespace

TEST(PolicyEvaluation, RandomSuccessorsChooseKrylovAndMatchLu)
{
    for (double gamma : {0.9, 0.99, 0.999}) {
        TabularMdp m = random_mdp(1500, 4, 3, 0, 5, gamma);
        Eigen::SparseMatrix<double> A;
        Eigen::VectorXd b;
        policy_system(m, random_policy(m, 9), A, b);
        PolicySolveInfo auto_info, lu_info;
        Expected<Eigen::VectorXd> v = detail::solve_policy_system(A, b, PolicySolver::kAuto, &auto_info);
        Expected<Eigen::VectorXd> lu = detail::solve_policy_system(A, b, PolicySolver::kLu, &lu_info);
        ASSERT_TRUE(v && lu);
        EXPECT_EQ(auto_info.used, PolicySolver::kKrylov) << "LU flop estimate " << auto_info.lu_flops_estimate;
        EXPECT_EQ(lu_info.used, PolicySolver::kLu);
        const double scale = b.lpNorm<Eigen::Infinity>() + v->lpNorm<Eigen::Infinity>();
        EXPECT_LE(auto_info.residual, 1e-13 * scale);
        EXPECT_LE((*v - *lu).lpNorm<Eigen::Infinity>(), 1e-13 * scale / (1.0 - gamma)) << "gamma " << gamma;
    }
}

TEST(PolicyEvaluation, BandedSuccessorsKeepLu)
{
    TabularMdp m = random_mdp(3000, 4, 3, 3, 6, 0.99);
    Eigen::SparseMatrix<double> A;
    Eigen::VectorXd b;
    policy_system(m, random_policy(m, 3), A, b);
    PolicySolveInfo info;
    Expected<Eigen::VectorXd> v = detail::solve_policy_system(A, b, PolicySolver::kAuto, &info);
    ASSERT_TRUE(v);
    EXPECT_EQ(info.used, PolicySolver::kLu) << "LU flop estimate " << info.lu_flops_estimate;
    EXPECT_LE(info.residual, 1e-12 * (b.lpNorm<Eigen::Infinity>() + v->lpNorm<Eigen::Infinity>()));
}

TEST(PolicyEvaluation, ForcedKrylovAgreesOnSmallProblems)
{
    TabularMdp m = random_mdp(200, 3, 2, 0, 7, 0.95);
    Eigen::SparseMatrix<double> A;
    Eigen::VectorXd b;
    policy_system(m, random_policy(m, 1), A, b);
    PolicySolveInfo info;
    Expected<Eigen::VectorXd> k = detail::solve_policy_system(A, b, PolicySolver::kKrylov, &info);
    Expected<Eigen::VectorXd> lu = detail::solve_policy_system(A, b, PolicySolver::kLu);
    ASSERT_TRUE(k && lu);
    EXPECT_EQ(info.used, PolicySolver::kKrylov);
    EXPECT_GT(info.krylov_iterations, 0);
    EXPECT_LE((*k - *lu).lpNorm<Eigen::Infinity>(), 1e-10 * (1.0 + lu->lpNorm<Eigen::Infinity>()));
}

TEST(PolicyEvaluation, OptimalPolicyOnRandomSuccessorsIsExactlyOptimal)
{
    TabularMdp m = random_mdp(1000, 4, 3, 0, 8, 0.95);
    Expected<ValueFunction> opt = optimal_policy(m, kTheta);
    ASSERT_TRUE(opt);
    {
        // The policy's own system must take the Krylov path here.
        Eigen::SparseMatrix<double> A0;
        Eigen::VectorXd b0;
        policy_system(m, opt->policy, A0, b0);
        PolicySolveInfo info;
        ASSERT_TRUE(detail::solve_policy_system(A0, b0, PolicySolver::kAuto, &info));
        EXPECT_EQ(info.used, PolicySolver::kKrylov);
    }
    // Its value by LU, and no action improves on it beyond the tie tolerance.
    Eigen::SparseMatrix<double> A;
    Eigen::VectorXd b;
    policy_system(m, opt->policy, A, b);
    Expected<Eigen::VectorXd> lu = detail::solve_policy_system(A, b, PolicySolver::kLu);
    ASSERT_TRUE(lu);
    EXPECT_LE((opt->V - *lu).lpNorm<Eigen::Infinity>(), 1e-10);
    Eigen::VectorXd Q = row_rewards(m, kTheta) + m.discount * (m.P * *lu);
    for (int r = 0; r < m.num_rows(); ++r)
        ASSERT_LE(Q(r), (*lu)(m.row_state[r]) + 1e-9 * (1.0 + std::fabs((*lu)(m.row_state[r])))) << "row " << r;
    // Value iteration agrees to its tolerance.
    Expected<ValueFunction> vi = value_iteration(m, kTheta, 1e-11);
    ASSERT_TRUE(vi);
    EXPECT_LE((vi->V - opt->V).lpNorm<Eigen::Infinity>(), 1e-8);
}
