// The cluster-pair kernels for AVX2 with FMA (built with -mavx2 -mfma): two ymm registers per
// j-cluster, 1/√u from the single-precision estimate (12 bits) and three Newton steps in double.
#include <immintrin.h>

#include "cluster_kernels.hpp"

namespace sphx::cluster::avx2 {

using V = double __attribute__((vector_size(32)));
constexpr const char* kIsaName = "avx2";

namespace {
inline __m256d reg(V a) { return __builtin_bit_cast(__m256d, a); }
inline V vec(__m256d a) { return __builtin_bit_cast(V, a); }
inline V fmadd(V a, V b, V c) { return vec(_mm256_fmadd_pd(reg(a), reg(b), reg(c))); }
inline V rsqrt(V u) {
  const __m256d x = reg(u);
  const __m256d half = _mm256_mul_pd(x, _mm256_set1_pd(0.5));
  __m256d y = _mm256_cvtps_pd(_mm_rsqrt_ps(_mm256_cvtpd_ps(x)));  // u in [1e-30, 4]: a normal float
  for (int step = 0; step < 3; ++step) {
    const __m256d t = _mm256_fnmadd_pd(_mm256_mul_pd(half, y), y, _mm256_set1_pd(1.5));
    y = _mm256_mul_pd(y, t);
  }
  return vec(y);
}
inline std::size_t compress(V d2, V cut, double* out) { return compressWhereBelow(d2, d2, cut, out); }
inline std::size_t compressAbove(V v, V p, double* out) { return compressWhereBelow(v, p, v, out); }
inline unsigned lanesBelow(V a, V b) {
  return static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(__builtin_bit_cast(__m256d, a), __builtin_bit_cast(__m256d, b), _CMP_LT_OQ)));
}
inline std::size_t indices(unsigned keep, std::uint32_t base, std::uint32_t* out) {
  return indicesWhere(keep, base, 4, out);
}
}  // namespace

#include "cluster_kernels_body.inc"

}  // namespace sphx::cluster::avx2
