// The cluster-pair kernels for baseline x86-64 (SSE2, no target flags): four xmm registers per
// j-cluster.
#include <emmintrin.h>

#include <immintrin.h>

#include "cluster_kernels.hpp"

namespace sphx::cluster::sse2 {

using V = double __attribute__((vector_size(16)));
constexpr const char* kIsaName = "sse2";

namespace {
inline V fmadd(V a, V b, V c) { return a * b + c; }
inline std::size_t compress(V d2, V cut, double* out) { return compressWhereBelow(d2, d2, cut, out); }
inline std::size_t compressAbove(V v, V p, double* out) { return compressWhereBelow(v, p, v, out); }
inline V sqrtOf(V u) { return __builtin_bit_cast(V, _mm_sqrt_pd(__builtin_bit_cast(__m128d, u))); }
inline unsigned lanesBelow(V a, V b) {
  return static_cast<unsigned>(_mm_movemask_pd(_mm_cmplt_pd(__builtin_bit_cast(__m128d, a), __builtin_bit_cast(__m128d, b))));
}
inline std::size_t indices(unsigned keep, std::uint32_t base, std::uint32_t* out) {
  return indicesWhere<V>(keep, base, out);
}
}  // namespace

#include "cluster_kernels_body.inc"

}  // namespace sphx::cluster::sse2
