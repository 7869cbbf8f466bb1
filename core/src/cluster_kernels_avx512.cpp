// The cluster-pair kernels for AVX-512F (built with -mavx512f -mfma): one zmm register per j-cluster.
#include <immintrin.h>

#include "cluster_kernels.hpp"

namespace sphx::cluster::avx512 {

using V = double __attribute__((vector_size(64)));
constexpr const char* kIsaName = "avx512";

namespace {
inline __m512d reg(V a) { return __builtin_bit_cast(__m512d, a); }
inline V vec(__m512d a) { return __builtin_bit_cast(V, a); }
inline V fmadd(V a, V b, V c) { return vec(_mm512_fmadd_pd(reg(a), reg(b), reg(c))); }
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
inline V sqrtOf(V u) { return vec(_mm512_maskz_sqrt_pd(0xFF, reg(u))); }
inline unsigned lanesBelow(V a, V b) { return _mm512_cmp_pd_mask(reg(a), reg(b), _CMP_LT_OQ); }
// base + l for the set bits l of keep (< 8), compressed in a register; eight slots are written.
inline std::size_t indices(unsigned keep, std::uint32_t base, std::uint32_t* out) {
  const __m512i lanes = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(base)),
                                         _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 0, 0, 0, 0, 0, 0, 0));
  const __m512i packed = _mm512_maskz_compress_epi32(static_cast<__mmask16>(keep & 0xFFU), lanes);
  _mm512_mask_storeu_epi32(out, 0x00FF, packed);
  return static_cast<std::size_t>(__builtin_popcount(keep & 0xFFU));
}
}  // namespace







#include "cluster_kernels_body.inc"

}  // namespace sphx::cluster::avx512
