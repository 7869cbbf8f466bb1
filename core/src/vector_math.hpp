#pragma once
// Array forms of exp and log through glibc's vector math library (libmvec, within 4 ulp of the exact
// value), built for AVX-512, AVX2 and baseline x86-64 and chosen at run time. glibc declares its
// vector variants only under -ffast-math; the declarations below (the same functions) let these loops
// call them without relaxing any other arithmetic.
#include <cmath>
#include <cstddef>

extern "C" {
#pragma omp declare simd notinbranch
double exp(double) noexcept;
#pragma omp declare simd notinbranch
double log(double) noexcept;
}

namespace sphx::detail {

// y_i = K exp(e x_i)
__attribute__((target_clones("avx512f", "avx2", "default"))) inline void scaledExp(const double* __restrict x,
                                                                                 double* __restrict y, std::size_t n,
                                                                                 double e, double K) {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) y[i] = K * std::exp(e * x[i]);
}

// y_i = ln x_i
__attribute__((target_clones("avx512f", "avx2", "default"))) inline void logOf(const double* __restrict x,
                                                                             double* __restrict y, std::size_t n) {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) y[i] = std::log(x[i]);
}

}  // namespace sphx::detail
