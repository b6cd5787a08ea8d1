// The one SIMD helper written by hand (AVX2 builds only): a 4x4 transpose in registers, for the
// kernels' column-form scratch to and from arrays of rows (pure data movement: the same bits as
// the scalar copies the other build makes).
#pragma once
#if defined(FK_HAVE_AVX2)
#include <immintrin.h>

namespace fk {
namespace {

// rows a..d (4 values each) -> c[i] = (a[i], b[i], cc[i], d[i])
inline void transpose4(const double* a, const double* b, const double* cc, const double* d, __m256d* c) {
  const __m256d r0 = _mm256_loadu_pd(a), r1 = _mm256_loadu_pd(b), r2 = _mm256_loadu_pd(cc), r3 = _mm256_loadu_pd(d);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

}  // namespace
}  // namespace fk
#endif
