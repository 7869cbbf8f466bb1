// The cluster-pair kernels for AVX2 with FMA (built with -mavx2 -mfma): two ymm registers per
// j-cluster.
#include <immintrin.h>

#include "cluster_kernels.hpp"

namespace sphx::cluster::avx2 {

using V = double __attribute__((vector_size(32)));
constexpr const char* kIsaName = "avx2";

namespace {
inline __m256d reg(V a) { return __builtin_bit_cast(__m256d, a); }
inline V vec(__m256d a) { return __builtin_bit_cast(V, a); }
inline V fmadd(V a, V b, V c) { return vec(_mm256_fmadd_pd(reg(a), reg(b), reg(c))); }
inline std::size_t compress(V d2, V cut, double* out) { return compressWhereBelow(d2, d2, cut, out); }
inline std::size_t compressAbove(V v, V p, double* out) { return compressWhereBelow(v, p, v, out); }
inline V sqrtOf(V u) { return vec(_mm256_sqrt_pd(reg(u))); }
inline unsigned lanesBelow(V a, V b) {
  return static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(__builtin_bit_cast(__m256d, a), __builtin_bit_cast(__m256d, b), _CMP_LT_OQ)));
}
inline std::size_t indices(unsigned keep, std::uint32_t base, std::uint32_t* out) {
  return indicesWhere<V>(keep, base, out);
}
}  // namespace

#include "cluster_kernels_body.inc"

}  // namespace sphx::cluster::avx2
