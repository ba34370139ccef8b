// Vectorised exp and log over arrays (private header).
//
// The soft Bellman passes spend most of their time in exp and log; Eigen's
// SSE2 exp is slower here than glibc's scalar one. These kernels use AVX2+FMA
// when the CPU has them (checked once at run time, so one binary serves every
// x86-64 machine) and glibc's scalar exp/log otherwise. The AVX2 kernels are
// within 2 ulp of glibc for every finite input (learner/tests/vecmath_test.cpp
// checks it); lanes outside the fast path's range (under- or overflow,
// non-positive, subnormal, inf, NaN arguments of log) are computed by glibc,
// so edge cases behave exactly like std::exp / std::log. The choice depends
// only on the CPU, so results are bit-for-bit reproducible on one machine.
#ifndef MEMTIRL_LEARNER_VECMATH_HPP
#define MEMTIRL_LEARNER_VECMATH_HPP

namespace memtirl::learner::vecmath {

enum class Isa { kPortable, kAvx2Fma };

/** The kernels in use: AVX2+FMA when the CPU has them, unless overridden. */
Isa active_isa();

/** Tests and benchmarks only: choose the kernels (kAvx2Fma is ignored on a
 *  CPU without AVX2+FMA); returns the previous choice. Not thread-safe. */
Isa set_isa_for_testing(Isa isa);

/** y[i] = exp(x[i]) for i < n; x and y may be the same array. */
void exp(const double *x, double *y, int n);

/** y[i] = log(x[i]) for i < n; x and y may be the same array. */
void log(const double *x, double *y, int n);

} // namespace memtirl::learner::vecmath
#endif
