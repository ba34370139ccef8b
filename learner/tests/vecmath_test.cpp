// The vectorised exp/log kernels against glibc, and the causal passes that use
// them: AVX2+FMA and portable kernels agree to 1e-12, each is reproducible.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "memtirl/learner/causal_maxent.hpp"
#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/sampling.hpp"
#include "memtirl/learner/solvers.hpp"
#include "vecmath.hpp"

extern "C" {
#include "memtirl/onion_mdp.h"
}

using namespace memtirl::learner;
namespace vm = memtirl::learner::vecmath;

namespace {

// Restores the detected kernels when a test ends.
struct IsaGuard {
    vm::Isa saved = vm::active_isa();
    ~IsaGuard() { vm::set_isa_for_testing(saved); }
};

double rel_err(double got, double want)
{
    if (got == want)
        return 0.0;
    return std::fabs(got - want) / std::max(std::fabs(want), std::numeric_limits<double>::min());
}

std::vector<double> exp_arguments()
{
    std::vector<double> x = {0.0, -0.0, 1.0, -1.0, 0.5 * std::log(2.0), -708.0, 709.0, -707.99, 708.99,
                             -745.2, -745.0, -720.0, 709.8, 710.0, -1e300, 1e300, 1e-300, -1e-300};
    std::mt19937_64 g(1);
    std::uniform_real_distribution<double> wide(-740.0, 709.0), narrow(-30.0, 5.0);
    for (int i = 0; i < 200000; ++i)
        x.push_back(i % 2 ? wide(g) : narrow(g));
    return x;
}

std::vector<double> log_arguments()
{
    std::vector<double> x = {1.0, 2.0, 0.5, std::sqrt(2.0), std::nextafter(std::sqrt(2.0), 2.0),
                             std::numeric_limits<double>::min(), std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::denorm_min(), 1e-310};
    std::mt19937_64 g(2);
    std::uniform_real_distribution<double> mant(1.0, 2.0), near1(0.999, 1.001);
    std::uniform_int_distribution<int> ex(-1020, 1020);
    for (int i = 0; i < 200000; ++i)
        x.push_back(i % 3 ? std::ldexp(mant(g), ex(g)) : (i % 2 ? near1(g) : 1.0 + mant(g) * 7.0));
    return x;
}

} // namespace

TEST(Vecmath, ExpMatchesGlibcWithinTwoUlp)
{
    IsaGuard guard;
    for (vm::Isa isa : {vm::Isa::kPortable, vm::Isa::kAvx2Fma}) {
        vm::set_isa_for_testing(isa);
        std::vector<double> x = exp_arguments(), y(x.size());
        // Odd lengths exercise the tail of the vector loop.
        for (size_t off = 0; off < x.size(); off += 1001)
            vm::exp(x.data() + off, y.data() + off, static_cast<int>(std::min<size_t>(1001, x.size() - off)));
        double worst = 0.0;
        for (size_t i = 0; i < x.size(); ++i)
            worst = std::max(worst, rel_err(y[i], std::exp(x[i])));
        EXPECT_LE(worst, 4.5e-16) << "isa " << static_cast<int>(vm::active_isa());
    }
}

TEST(Vecmath, LogMatchesGlibcWithinTwoUlp)
{
    IsaGuard guard;
    for (vm::Isa isa : {vm::Isa::kPortable, vm::Isa::kAvx2Fma}) {
        vm::set_isa_for_testing(isa);
        std::vector<double> x = log_arguments(), y(x.size());
        for (size_t off = 0; off < x.size(); off += 999)
            vm::log(x.data() + off, y.data() + off, static_cast<int>(std::min<size_t>(999, x.size() - off)));
        double worst = 0.0, worst_abs = 0.0;
        for (size_t i = 0; i < x.size(); ++i) {
            double want = std::log(x[i]);
            // Near 1 log is tiny: bound the error relative to 1 ulp of 1 there.
            if (std::fabs(want) < 1e-3)
                worst_abs = std::max(worst_abs, std::fabs(y[i] - want));
            else
                worst = std::max(worst, rel_err(y[i], want));
        }
        EXPECT_LE(worst, 4.5e-16);
        EXPECT_LE(worst_abs, 2.3e-19);
        EXPECT_EQ(y[0], 0.0); // log 1 is exactly 0
    }
}

TEST(Vecmath, EdgeCasesBehaveLikeGlibc)
{
    IsaGuard guard;
    const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
    std::vector<double> ex = {inf, -inf, nan, -800.0, 800.0, 0.0, 1.0, 2.0, -744.0};
    std::vector<double> lx = {0.0, -0.0, -1.0, inf, -inf, nan, 4.9e-324, 1.0, 3.0};
    for (vm::Isa isa : {vm::Isa::kPortable, vm::Isa::kAvx2Fma}) {
        vm::set_isa_for_testing(isa);
        std::vector<double> ey(ex.size()), ly(lx.size());
        vm::exp(ex.data(), ey.data(), static_cast<int>(ex.size()));
        vm::log(lx.data(), ly.data(), static_cast<int>(lx.size()));
        for (size_t i = 0; i < ex.size(); ++i) {
            double want = std::exp(ex[i]);
            if (std::isnan(want))
                EXPECT_TRUE(std::isnan(ey[i])) << ex[i];
            else
                EXPECT_LE(rel_err(ey[i], want), 4.5e-16) << ex[i];
        }
        for (size_t i = 0; i < lx.size(); ++i) {
            double want = std::log(lx[i]);
            if (std::isnan(want))
                EXPECT_TRUE(std::isnan(ly[i])) << lx[i];
            else
                EXPECT_LE(rel_err(ly[i], want), 4.5e-16) << lx[i];
        }
    }
}

// In place (x and y the same array), as the noise-aware likelihood calls it:
// an out-of-range lane must be computed from its argument, not from the fast
// path's result already stored over it (exp(-5000) in place once gave inf).
TEST(Vecmath, InPlaceOutOfRangeLanesBehaveLikeGlibc)
{
    IsaGuard guard;
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<double> ex = {-5452.79, 0.0, -1.0, 800.0, -744.0, -2.0, -1e300, 3.0, -709.5};
    const std::vector<double> lx = {0.0, 1.0, 2.0, -1.0, 4.9e-324, 3.0, inf, 0.5, 1e-310};
    for (vm::Isa isa : {vm::Isa::kPortable, vm::Isa::kAvx2Fma}) {
        vm::set_isa_for_testing(isa);
        std::vector<double> ey = ex, ly = lx;
        vm::exp(ey.data(), ey.data(), static_cast<int>(ey.size()));
        vm::log(ly.data(), ly.data(), static_cast<int>(ly.size()));
        for (size_t i = 0; i < ex.size(); ++i)
            EXPECT_LE(rel_err(ey[i], std::exp(ex[i])), 4.5e-16) << "exp " << ex[i];
        for (size_t i = 0; i < lx.size(); ++i) {
            double want = std::log(lx[i]);
            if (std::isnan(want))
                EXPECT_TRUE(std::isnan(ly[i])) << "log " << lx[i];
            else
                EXPECT_LE(rel_err(ly[i], want), 4.5e-16) << "log " << lx[i];
        }
    }
}

TEST(Vecmath, CausalPassesAgreeAcrossKernelsAndRepeatBitForBit)
{
    IsaGuard guard;
    Expected<TabularMdp> mdp = onion_mdp(OM_START_UNIFORM);
    ASSERT_TRUE(mdp);
    Expected<std::vector<Behaviour>> bs = load_behaviours("");
    ASSERT_TRUE(bs);
    std::vector<Policy> pols;
    for (const Behaviour &b : *bs)
        pols.push_back(optimal_policy(*mdp, b.theta)->policy);
    Expected<std::vector<Trajectory>> demos = sample_demonstrations(*mdp, pols, 24, 40, 11);
    ASSERT_TRUE(demos);
    Eigen::VectorXd theta = 3.0 * (*bs)[1].theta, w = Eigen::VectorXd::LinSpaced(24, 0.1, 2.0);
    Eigen::VectorXd ll[2], g[2];
    for (int pass = 0; pass < 2; ++pass) {
        vm::set_isa_for_testing(pass == 0 ? vm::Isa::kPortable : vm::Isa::kAvx2Fma);
        CausalMaxEnt c(*mdp);
        ASSERT_TRUE(c.prepare(*demos).is_ok());
        ASSERT_TRUE(c.backward(theta).is_ok());
        ll[pass] = c.log_likelihoods();
        g[pass] = c.gradient(w);
        // The same kernels give the same bits again.
        ASSERT_TRUE(c.backward(theta).is_ok());
        EXPECT_EQ((c.log_likelihoods() - ll[pass]).cwiseAbs().maxCoeff(), 0.0);
        EXPECT_EQ((c.gradient(w) - g[pass]).cwiseAbs().maxCoeff(), 0.0);
        // Against the independent soft value iteration, step by step.
        Expected<SoftValueResult> sv = soft_value_iteration(*mdp, theta, 40, 1.0);
        ASSERT_TRUE(sv);
        for (int i = 0; i < c.num_demos(); ++i) {
            Eigen::VectorXd lp = c.step_log_policy(i);
            for (int t = 0; t < lp.size(); ++t)
                ASSERT_NEAR(lp(t), sv->log_policy(c.demo_rows(i)[t], t), 1e-12);
        }
    }
    EXPECT_LE((ll[0] - ll[1]).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + ll[0].cwiseAbs().maxCoeff()));
    EXPECT_LE((g[0] - g[1]).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + g[0].cwiseAbs().maxCoeff()));
}
