// Vectorised exp/log: AVX2+FMA kernels chosen at run time, glibc otherwise.
#include "vecmath.hpp"

#include <cmath>
#include <cstdint>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MEMTIRL_VECMATH_X86 1
#include <immintrin.h>
#else
#define MEMTIRL_VECMATH_X86 0
#endif

namespace memtirl::learner::vecmath {

namespace {

bool cpu_has_avx2_fma()
{
#if MEMTIRL_VECMATH_X86
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    return false;
#endif
}

Isa detected_isa() { return cpu_has_avx2_fma() ? Isa::kAvx2Fma : Isa::kPortable; }

Isa &current_isa()
{
    static Isa isa = detected_isa();
    return isa;
}

#if MEMTIRL_VECMATH_X86

// exp: x = n ln2 + r with |r| <= ln2/2 (ln2 split in two so n ln2 is exact
// enough), exp(r) by its Taylor polynomial of degree 13 (truncation below
// 5e-18 relative), then scaled by 2^n built in the exponent bits. The fast
// path covers [-708, 709], where 2^n and the result are normal numbers.
__attribute__((target("avx2,fma"))) __m256d exp4(__m256d x)
{
    const __m256d log2e = _mm256_set1_pd(1.4426950408889634074);
    const __m256d ln2_hi = _mm256_set1_pd(6.93147180369123816490e-01);
    const __m256d ln2_lo = _mm256_set1_pd(1.90821492927058770002e-10);
    // 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
    const __m256d shifter = _mm256_set1_pd(6755399441055744.0);
    __m256d t = _mm256_fmadd_pd(x, log2e, shifter);
    __m256d n = _mm256_sub_pd(t, shifter);
    __m256d r = _mm256_fnmadd_pd(n, ln2_hi, x);
    r = _mm256_fnmadd_pd(n, ln2_lo, r);
    static const double c[14] = {1.0,
                                 1.0,
                                 1.0 / 2,
                                 1.0 / 6,
                                 1.0 / 24,
                                 1.0 / 120,
                                 1.0 / 720,
                                 1.0 / 5040,
                                 1.0 / 40320,
                                 1.0 / 362880,
                                 1.0 / 3628800,
                                 1.0 / 39916800,
                                 1.0 / 479001600,
                                 1.0 / 6227020800.0};
    __m256d p = _mm256_set1_pd(c[13]);
    for (int k = 12; k >= 0; --k)
        p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(c[k]));
    // The low bits of t hold n + 2^51; (n + 1023) << 52 is 2^n (the 2^51 bit
    // shifts out).
    __m256i bits = _mm256_slli_epi64(_mm256_add_epi64(_mm256_castpd_si256(t), _mm256_set1_epi64x(1023)), 52);
    return _mm256_mul_pd(p, _mm256_castsi256_pd(bits));
}

// log (fdlibm's e_log.c, vectorised): x = 2^e m with m in [sqrt(2)/2, sqrt(2)),
// f = m - 1, log(1 + f) = f - (f^2/2 - s (f^2/2 + R(s^2))), s = f / (2 + f),
// R a minimax polynomial; error below 1 ulp. Fast path: positive normal finite x.
__attribute__((target("avx2,fma"))) __m256d log4(__m256d x)
{
    const __m256i bits = _mm256_castpd_si256(x);
    const __m256i mant_mask = _mm256_set1_epi64x(0x000FFFFFFFFFFFFFLL);
    const __m256i one_bits = _mm256_set1_epi64x(0x3FF0000000000000LL);
    __m256d m = _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(bits, mant_mask), one_bits));
    // Biased exponent as a double: or it into 2^52's mantissa, subtract 2^52.
    const __m256i two52_bits = _mm256_set1_epi64x(0x4330000000000000LL);
    __m256d e = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(bits, 52), two52_bits)),
                              _mm256_set1_pd(4503599627370496.0 + 1023.0));
    __m256d big = _mm256_cmp_pd(m, _mm256_set1_pd(1.41421356237309504880), _CMP_GT_OQ);
    m = _mm256_blendv_pd(m, _mm256_mul_pd(m, _mm256_set1_pd(0.5)), big);
    e = _mm256_add_pd(e, _mm256_and_pd(big, _mm256_set1_pd(1.0)));
    __m256d f = _mm256_sub_pd(m, _mm256_set1_pd(1.0));
    __m256d s = _mm256_div_pd(f, _mm256_add_pd(_mm256_set1_pd(2.0), f));
    __m256d z = _mm256_mul_pd(s, s);
    __m256d w = _mm256_mul_pd(z, z);
    __m256d t1 = _mm256_fmadd_pd(w, _mm256_set1_pd(1.479819860511658591e-01), _mm256_set1_pd(1.818357216161805012e-01));
    t1 = _mm256_fmadd_pd(w, t1, _mm256_set1_pd(2.857142874366239149e-01));
    t1 = _mm256_fmadd_pd(w, t1, _mm256_set1_pd(6.666666666666735130e-01));
    t1 = _mm256_mul_pd(z, t1);
    __m256d t2 = _mm256_fmadd_pd(w, _mm256_set1_pd(1.531383769920937332e-01), _mm256_set1_pd(2.222219843214978396e-01));
    t2 = _mm256_fmadd_pd(w, t2, _mm256_set1_pd(3.999999999940941908e-01));
    t2 = _mm256_mul_pd(w, t2);
    __m256d R = _mm256_add_pd(t1, t2);
    __m256d hfsq = _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_mul_pd(f, f));
    const __m256d ln2_hi = _mm256_set1_pd(6.93147180369123816490e-01);
    const __m256d ln2_lo = _mm256_set1_pd(1.90821492927058770002e-10);
    // e ln2_hi - ((hfsq - (s (hfsq + R) + e ln2_lo)) - f)
    __m256d inner = _mm256_fmadd_pd(s, _mm256_add_pd(hfsq, R), _mm256_mul_pd(e, ln2_lo));
    return _mm256_fmsub_pd(e, ln2_hi, _mm256_sub_pd(_mm256_sub_pd(hfsq, inner), f));
}

__attribute__((target("avx2,fma"))) void exp_avx2(const double *x, double *y, int n)
{
    const __m256d lo = _mm256_set1_pd(-708.0), hi = _mm256_set1_pd(709.0);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d v = _mm256_loadu_pd(x + i);
        __m256d ok = _mm256_and_pd(_mm256_cmp_pd(v, lo, _CMP_GE_OQ), _mm256_cmp_pd(v, hi, _CMP_LE_OQ));
        int mask = _mm256_movemask_pd(ok);
        __m256d r = exp4(v);
        if (mask != 0xF) {
            // From the loaded lanes: in place, x[i + q] is overwritten below.
            double in[4];
            _mm256_storeu_pd(in, v);
            _mm256_storeu_pd(y + i, r);
            for (int q = 0; q < 4; ++q)
                if (!(mask & (1 << q)))
                    y[i + q] = std::exp(in[q]);
        } else {
            _mm256_storeu_pd(y + i, r);
        }
    }
    if (i < n) {
        double buf[4] = {0, 0, 0, 0};
        for (int q = 0; q < n - i; ++q)
            buf[q] = x[i + q];
        __m256d r = exp4(_mm256_loadu_pd(buf));
        double out[4];
        _mm256_storeu_pd(out, r);
        for (int q = 0; q < n - i; ++q)
            y[i + q] = buf[q] >= -708.0 && buf[q] <= 709.0 ? out[q] : std::exp(buf[q]);
    }
}

__attribute__((target("avx2,fma"))) void log_avx2(const double *x, double *y, int n)
{
    const __m256d lo = _mm256_set1_pd(2.2250738585072014e-308), hi = _mm256_set1_pd(1.7976931348623157e308);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d v = _mm256_loadu_pd(x + i);
        __m256d ok = _mm256_and_pd(_mm256_cmp_pd(v, lo, _CMP_GE_OQ), _mm256_cmp_pd(v, hi, _CMP_LE_OQ));
        int mask = _mm256_movemask_pd(ok);
        __m256d r = log4(v);
        if (mask != 0xF) {
            // From the loaded lanes: in place, x[i + q] is overwritten below.
            double in[4];
            _mm256_storeu_pd(in, v);
            _mm256_storeu_pd(y + i, r);
            for (int q = 0; q < 4; ++q)
                if (!(mask & (1 << q)))
                    y[i + q] = std::log(in[q]);
        } else {
            _mm256_storeu_pd(y + i, r);
        }
    }
    if (i < n) {
        double buf[4] = {1, 1, 1, 1};
        for (int q = 0; q < n - i; ++q)
            buf[q] = x[i + q];
        __m256d r = log4(_mm256_loadu_pd(buf));
        double out[4];
        _mm256_storeu_pd(out, r);
        for (int q = 0; q < n - i; ++q)
            y[i + q] = buf[q] >= 2.2250738585072014e-308 && buf[q] <= 1.7976931348623157e308 ? out[q]
                                                                                             : std::log(buf[q]);
    }
}

#endif

} // namespace

Isa active_isa() { return current_isa(); }

Isa set_isa_for_testing(Isa isa)
{
    Isa prev = current_isa();
    current_isa() = (isa == Isa::kAvx2Fma && !cpu_has_avx2_fma()) ? Isa::kPortable : isa;
    return prev;
}

void exp(const double *x, double *y, int n)
{
#if MEMTIRL_VECMATH_X86
    if (current_isa() == Isa::kAvx2Fma) {
        exp_avx2(x, y, n);
        return;
    }
#endif
    for (int i = 0; i < n; ++i)
        y[i] = std::exp(x[i]);
}

void log(const double *x, double *y, int n)
{
#if MEMTIRL_VECMATH_X86
    if (current_isa() == Isa::kAvx2Fma) {
        log_avx2(x, y, n);
        return;
    }
#endif
    for (int i = 0; i < n; ++i)
        y[i] = std::log(x[i]);
}

} // namespace memtirl::learner::vecmath
