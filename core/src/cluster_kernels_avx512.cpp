// The cluster-pair kernels for AVX-512F (built with -mavx512f -mfma): one zmm register per j-cluster,
// 1/√u from vrsqrt14pd (14 bits) and two Newton steps.
#include <immintrin.h>

#include "cluster_kernels.hpp"

namespace sphx::cluster::avx512 {

using V = double __attribute__((vector_size(64)));
constexpr const char* kIsaName = "avx512";

namespace {
inline __m512d reg(V a) { return __builtin_bit_cast(__m512d, a); }
inline V vec(__m512d a) { return __builtin_bit_cast(V, a); }
inline V fmadd(V a, V b, V c) { return vec(_mm512_fmadd_pd(reg(a), reg(b), reg(c))); }
inline V rsqrt(V u) {
  const __m512d x = reg(u);
  const __m512d half = _mm512_mul_pd(x, _mm512_set1_pd(0.5));
  __m512d y = _mm512_maskz_rsqrt14_pd(0xFF, x);
  for (int step = 0; step < 2; ++step) {
    const __m512d t = _mm512_fnmadd_pd(_mm512_mul_pd(half, y), y, _mm512_set1_pd(1.5));  // 1.5 − u y²/2
    y = _mm512_mul_pd(y, t);
  }
  return vec(y);
}
inline std::size_t compress(V d2, V cut, double* out) {
  const __mmask8 keep = _mm512_cmp_pd_mask(reg(d2), reg(cut), _CMP_LT_OQ);
  _mm512_storeu_pd(out, _mm512_maskz_compress_pd(keep, reg(d2)));  // the register form: fast everywhere
  return static_cast<std::size_t>(__builtin_popcount(keep));
}
inline std::size_t compressAbove(V v, V p, double* out) {
  const __mmask8 keep = _mm512_cmp_pd_mask(reg(p), reg(v), _CMP_LT_OQ);
  _mm512_storeu_pd(out, _mm512_maskz_compress_pd(keep, reg(v)));
  return static_cast<std::size_t>(__builtin_popcount(keep));
}
inline unsigned lanesBelow(V a, V b) { return _mm512_cmp_pd_mask(reg(a), reg(b), _CMP_LT_OQ); }
}  // namespace







#include "cluster_kernels_body.inc"

}  // namespace sphx::cluster::avx512
