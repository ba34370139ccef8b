// Solvers against brute-force enumeration on a tiny MDP.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/solvers.hpp"
#include "test_util.hpp"

using namespace memtirl::learner;
using memtirl::learner::testing::tiny_mdp;

namespace {

// Calls visit(prob_weight_factors...) for every trajectory of T steps from s0:
// states, rows and nonzeros along the path.
void enumerate(const TabularMdp &m, int s0, int T,
               const std::function<void(const std::vector<int> &, const std::vector<int> &,
                                        const std::vector<int> &)> &visit)
{
    std::vector<int> st{s0}, rows, nzs;
    std::function<void()> rec = [&]() {
        if ((int)rows.size() == T) {
            visit(st, rows, nzs);
            return;
        }
        int s = st.back();
        for (int r = m.state_row_begin[s]; r < m.state_row_begin[s + 1]; ++r)
            for (int j = m.P.outerIndexPtr()[r]; j < m.P.outerIndexPtr()[r + 1]; ++j) {
                rows.push_back(r);
                nzs.push_back(j);
                st.push_back(m.P.innerIndexPtr()[j]);
                rec();
                st.pop_back();
                nzs.pop_back();
                rows.pop_back();
            }
    };
    rec();
}

const Eigen::Vector2d kTheta(0.7, -1.3);

} // namespace

TEST(TinyMdp, BuildsAndValidates)
{
    TabularMdp m = tiny_mdp();
    ASSERT_EQ(m.num_states, 3);
    EXPECT_TRUE(m.validate().is_ok()) << m.validate().message();
    EXPECT_EQ(m.num_rows(), 5);
    EXPECT_EQ(m.num_nonzeros(), 11);
    EXPECT_EQ(m.row_of(1, 1), -1);
    EXPECT_GE(m.row_of(2, 1), 0);
}

TEST(TrajectoryMaxEnt, PartitionAndFeaturesMatchEnumeration)
{
    TabularMdp m = tiny_mdp();
    const int T = 4;
    TrajectoryMaxEnt eng(m);
    ASSERT_TRUE(eng.backward(kTheta, T).is_ok());
    Eigen::VectorXd total_f = Eigen::VectorXd::Zero(2), total_nz = Eigen::VectorXd::Zero(m.num_nonzeros());
    for (int s0 = 0; s0 < 3; ++s0) {
        double Z = 0.0;
        Eigen::VectorXd ef = Eigen::VectorXd::Zero(2), enz = Eigen::VectorXd::Zero(m.num_nonzeros());
        enumerate(m, s0, T, [&](const std::vector<int> &, const std::vector<int> &, const std::vector<int> &nz) {
            double p = 1.0;
            Eigen::VectorXd f = Eigen::VectorXd::Zero(2);
            for (int j : nz) {
                p *= m.P.valuePtr()[j];
                f += m.phi.row(j).transpose();
            }
            double w = p * std::exp(kTheta.dot(f));
            Z += w;
            ef += w * f;
            for (int j : nz)
                enz(j) += w;
        });
        ef /= Z;
        enz /= Z;
        EXPECT_NEAR(eng.log_partition(s0, T), std::log(Z), 1e-9);
        Eigen::VectorXd e = Eigen::VectorXd::Zero(3);
        e(s0) = 1.0;
        Eigen::VectorXd nzc;
        Eigen::VectorXd got = eng.expected_features(e, T, &nzc);
        EXPECT_LT((got - ef).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((nzc - enz).cwiseAbs().maxCoeff(), 1e-9);
        total_f += m.start(s0) * ef;
        total_nz += m.start(s0) * enz;
    }
    Eigen::VectorXd nzc;
    EXPECT_LT((eng.expected_features(m.start, T, &nzc) - total_f).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((nzc - total_nz).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SoftValueIteration, PolicyValueAndVisitationMatchEnumeration)
{
    TabularMdp m = tiny_mdp();
    const int T = 4;
    Expected<SoftValueResult> sv = soft_value_iteration(m, kTheta, T, 1.0);
    ASSERT_TRUE(sv) << sv.error();
    Expected<Visitation> vis = forward_visitation(m, sv->log_policy, m.start, T);
    ASSERT_TRUE(vis) << vis.error();
    Eigen::VectorXd state = Eigen::VectorXd::Zero(3), row = Eigen::VectorXd::Zero(m.num_rows());
    Eigen::VectorXd feat = Eigen::VectorXd::Zero(2);
    double total_p = 0.0;
    for (int s0 = 0; s0 < 3; ++s0) {
        double soft_return = 0.0, p0 = 0.0;
        enumerate(m, s0, T, [&](const std::vector<int> &st, const std::vector<int> &rows, const std::vector<int> &nz) {
            double p = 1.0, ret = 0.0;
            for (int t = 0; t < T; ++t) {
                double lp = sv->log_policy(rows[t], t);
                p *= std::exp(lp) * m.P.valuePtr()[nz[t]];
                ret += kTheta.dot(m.phi.row(nz[t]).transpose()) - lp;
            }
            p0 += p;
            soft_return += p * ret;
            for (int t = 0; t < T; ++t) {
                state(st[t]) += m.start(s0) * p;
                row(rows[t]) += m.start(s0) * p;
                feat += m.start(s0) * p * m.phi.row(nz[t]).transpose();
            }
        });
        EXPECT_NEAR(p0, 1.0, 1e-12);
        // Soft value = expected reward plus causal entropy.
        EXPECT_NEAR(sv->V(s0, 0), soft_return, 1e-9);
        total_p += m.start(s0) * p0;
    }
    EXPECT_NEAR(total_p, 1.0, 1e-12);
    EXPECT_LT((vis->state - state).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((vis->row - row).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((vis->features - feat).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SoftValueIteration, DiscountedIsTheSoftBellmanFixedPoint)
{
    TabularMdp m = tiny_mdp(0.9);
    Expected<SoftValueResult> sv = soft_value_iteration_discounted(m, kTheta, 1e-12);
    ASSERT_TRUE(sv) << sv.error();
    Eigen::VectorXd Q = row_rewards(m, kTheta) + m.discount * (m.P * sv->V.col(0));
    for (int s = 0; s < 3; ++s) {
        double acc = 0.0, psum = 0.0;
        for (int r = m.state_row_begin[s]; r < m.state_row_begin[s + 1]; ++r) {
            acc += std::exp(Q(r));
            psum += std::exp(sv->log_policy(r, 0));
        }
        EXPECT_NEAR(sv->V(s, 0), std::log(acc), 1e-10);
        EXPECT_NEAR(psum, 1.0, 1e-12);
    }
    // A long finite horizon approaches the discounted solution.
    Expected<SoftValueResult> fin = soft_value_iteration(m, kTheta, 600, 0.9);
    ASSERT_TRUE(fin);
    EXPECT_LT((fin->V.col(0) - sv->V.col(0)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ValueIteration, OptimalPolicyBeatsEveryDeterministicPolicy)
{
    TabularMdp m = tiny_mdp(0.9);
    Expected<ValueFunction> opt = optimal_policy(m, kTheta);
    ASSERT_TRUE(opt) << opt.error();
    Expected<ValueFunction> vi = value_iteration(m, kTheta, 1e-12);
    ASSERT_TRUE(vi);
    EXPECT_LT((vi->V - opt->V).cwiseAbs().maxCoeff(), 1e-9);
    // Enumerate all 2 * 1 * 2 deterministic policies; evaluate each exactly
    // and by a long fixed-point iteration.
    Eigen::VectorXd best = Eigen::VectorXd::Constant(3, -1e300);
    Eigen::VectorXd rbar = row_rewards(m, kTheta);
    for (int a0 = 0; a0 < 2; ++a0)
        for (int a2 = 0; a2 < 2; ++a2) {
            Policy pi{a0, 0, a2};
            Expected<Eigen::VectorXd> V = evaluate_policy(m, kTheta, pi);
            ASSERT_TRUE(V) << V.error();
            Eigen::VectorXd it = Eigen::VectorXd::Zero(3);
            for (int k = 0; k < 2000; ++k) {
                Eigen::VectorXd n(3);
                for (int s = 0; s < 3; ++s) {
                    int r = m.row_of(s, pi[s]);
                    n(s) = rbar(r) + m.discount * m.P.row(r).dot(it);
                }
                it = n;
            }
            EXPECT_LT((*V - it).cwiseAbs().maxCoeff(), 1e-9);
            best = best.cwiseMax(*V);
        }
    EXPECT_LT((opt->V - best).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(CausalMaxEnt, LogLikelihoodIsSumOfLogPolicy)
{
    TabularMdp m = tiny_mdp();
    Trajectory t;
    t.states = {0, 1, 2, 2};
    t.actions = {0, 0, 1};
    ASSERT_TRUE(validate_trajectory(m, t).is_ok());
    CausalMaxEnt c(m);
    ASSERT_TRUE(c.prepare({t}).is_ok());
    ASSERT_TRUE(c.backward(kTheta).is_ok());
    Expected<SoftValueResult> sv = soft_value_iteration(m, kTheta, 3, 1.0);
    ASSERT_TRUE(sv);
    double expect = sv->log_policy(m.row_of(0, 0), 0) + sv->log_policy(m.row_of(1, 0), 1) +
                    sv->log_policy(m.row_of(2, 1), 2);
    EXPECT_NEAR(c.log_likelihoods()(0), expect, 1e-12);
}

TEST(Solvers, RejectBadTheta)
{
    TabularMdp m = tiny_mdp();
    Expected<ValueFunction> r = optimal_policy(m, Eigen::VectorXd::Zero(3));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("theta has 3 weights"), std::string::npos) << r.error();
    Eigen::VectorXd nan(2);
    nan << 0.0, std::nan("");
    Expected<SoftValueResult> s = soft_value_iteration(m, nan, 3);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().find("NaN"), std::string::npos) << s.error();
    TrajectoryMaxEnt eng(m);
    EXPECT_FALSE(eng.backward(nan, 3).is_ok());
}
