// TrajectoryMaxEnt's forward pass against the per-nonzero streaming pass
// written out here from the same backward recursion (an independent
// implementation): the same expected features and per-nonzero counts to
// 1e-12, on random successors with absorbing states and start weights that
// leave some states without mass, and the same bits when repeated. Written
// for a per-state variant of the forward pass (docs/performance.md, issue 18
// deliverable 3), which was measured and not kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "memtirl/learner/solvers.hpp"

using namespace memtirl::learner;

namespace {

// S states x A actions with succ successors anywhere; every 7th state has no
// admissible action (absorbing), one-hot-ish features.
TabularMdp random_mdp(int S, int A, int succ, unsigned seed)
{
    std::mt19937 g(seed);
    TabularMdp m;
    m.num_states = S;
    m.num_actions = A;
    m.num_features = 4;
    m.discount = 1.0;
    m.horizon = 20;
    m.state_row_begin.assign(S + 1, 0);
    std::vector<Eigen::Triplet<double>> trip;
    int r = 0;
    for (int s = 0; s < S; ++s) {
        m.state_row_begin[s] = r;
        if (s % 7 == 3)
            continue;
        for (int a = 0; a < A; ++a, ++r) {
            m.row_state.push_back(s);
            m.row_action.push_back(a);
            std::vector<int> cols;
            while (static_cast<int>(cols.size()) < succ) {
                int c = static_cast<int>(g() % S);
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
    }
    m.state_row_begin[S] = r;
    m.P.resize(r, S);
    m.P.setFromTriplets(trip.begin(), trip.end());
    m.P.makeCompressed();
    m.phi.resize(m.P.nonZeros(), 4);
    for (int j = 0; j < m.phi.rows(); ++j)
        for (int k = 0; k < 4; ++k)
            m.phi(j, k) = (g() % 4 == 0) ? 1.0 : 0.0;
    m.expected_phi.setZero(r, 4);
    for (int q = 0; q < r; ++q)
        for (int j = m.P.outerIndexPtr()[q]; j < m.P.outerIndexPtr()[q + 1]; ++j)
            m.expected_phi.row(q) += m.P.valuePtr()[j] * m.phi.row(j);
    m.start = Eigen::VectorXd::Constant(S, 1.0 / S);
    return m;
}

// The earlier implementation: scaled backward, then every step adds each
// nonzero's mass to the per-nonzero occupancy and scatters it to d_{t+1}.
Eigen::VectorXd streaming_reference(const TabularMdp &m, const Eigen::VectorXd &theta, int T,
                                    const Eigen::VectorXd &start, Eigen::VectorXd *occ_out)
{
    const int S = m.num_states, nnz = m.num_nonzeros();
    const int *outer = m.P.outerIndexPtr(), *inner = m.P.innerIndexPtr();
    Eigen::VectorXd w = m.phi * theta;
    for (int j = 0; j < nnz; ++j)
        w(j) = m.P.valuePtr()[j] * std::exp(w(j));
    Eigen::MatrixXd W(S, T + 1);
    Eigen::VectorXd L(T + 1);
    W.col(0).setOnes();
    L(0) = 0.0;
    for (int k = 1; k <= T; ++k) {
        double mx = 0.0;
        for (int s = 0; s < S; ++s) {
            int rb = m.state_row_begin[s], re = m.state_row_begin[s + 1];
            double acc = rb == re ? W(s, k - 1) : 0.0;
            for (int j = rb == re ? 0 : outer[rb]; rb != re && j < outer[re]; ++j)
                acc += w(j) * W(inner[j], k - 1);
            W(s, k) = acc;
            mx = std::max(mx, acc);
        }
        W.col(k) /= mx;
        L(k) = L(k - 1) + std::log(mx);
    }
    Eigen::VectorXd occ = Eigen::VectorXd::Zero(nnz), d = start, dn(S);
    for (int t = 0; t < T; ++t) {
        const int k = T - t;
        const double ratio = std::exp(L(k - 1) - L(k));
        dn.setZero();
        for (int s = 0; s < S; ++s) {
            int rb = m.state_row_begin[s], re = m.state_row_begin[s + 1];
            if (d(s) == 0.0)
                continue;
            if (rb == re) {
                dn(s) += d(s);
                continue;
            }
            if (!(W(s, k) > 0.0))
                continue;
            double u = d(s) * ratio / W(s, k);
            for (int j = outer[rb]; j < outer[re]; ++j) {
                double x = u * w(j) * W(inner[j], k - 1);
                occ(j) += x;
                dn(inner[j]) += x;
            }
        }
        d.swap(dn);
    }
    *occ_out = occ;
    return m.phi.transpose() * occ;
}

double rel_diff(const Eigen::VectorXd &a, const Eigen::VectorXd &b)
{
    return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

TEST(TrajectoryForward, SameAsThePerNonzeroStreamingPassAndRepeatable)
{
    for (unsigned seed : {1u, 2u, 3u}) {
        TabularMdp m = random_mdp(400 + 300 * static_cast<int>(seed), 3, 3, seed);
        ASSERT_TRUE(m.validate().is_ok()) << m.validate().message();
        Eigen::VectorXd theta(4);
        theta << 0.7, -1.3, 0.2, 2.5;
        Eigen::VectorXd start = Eigen::VectorXd::Zero(m.num_states);
        for (int s = 0; s < m.num_states; s += 5)
            start(s) = 1.0 + s % 3; // some states without mass, absorbing ones among them
        TrajectoryMaxEnt eng(m);
        for (int T : {1, 7, 30}) {
            ASSERT_TRUE(eng.backward(theta, T + 2).is_ok());
            Eigen::VectorXd occ, ref_occ;
            Eigen::VectorXd f = eng.expected_features(start, T, &occ);
            Eigen::VectorXd ref = streaming_reference(m, theta, T, start, &ref_occ);
            EXPECT_LT(rel_diff(f, ref), 1e-12) << "seed " << seed << " T " << T;
            EXPECT_LT(rel_diff(occ, ref_occ), 1e-12) << "seed " << seed << " T " << T;
            Eigen::VectorXd occ2;
            Eigen::VectorXd f2 = eng.expected_features(start, T, &occ2);
            EXPECT_EQ(std::memcmp(f.data(), f2.data(), sizeof(double) * f.size()), 0);
            EXPECT_EQ(std::memcmp(occ.data(), occ2.data(), sizeof(double) * occ.size()), 0);
        }
        Eigen::VectorXd none;
        EXPECT_EQ(eng.expected_features(start, 0, &none).cwiseAbs().sum(), 0.0);
    }
}

}  // namespace
