#pragma once
// The distance pass of the sweep's density tables (sweep_density.cpp for eq. (2), sweep_density_kernels.cpp
// for the other kernels): every distance from one particle, and a fast guess of its bin on a log grid.
// Private to the core.
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace sphx::detail {

// A fast lower bound on floor(m · log2(r/h0)) from the bits of d²/h0² (d² ≥ 0), branch-free so the loop
// vectorises; the caller raises it to the exact bin against the boundaries. Below h_0 it is meaningless
// (the caller clamps it to the bin below h_0).
inline std::int32_t binGuess(double scaled2, double halfM) {
  const auto bits = std::bit_cast<std::uint64_t>(scaled2);
  const auto hi = static_cast<std::int32_t>(bits >> 32U);
  const auto e = static_cast<double>((hi >> 20) - 1023);
  const double f = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL) - 1.0;
  // A least-squares quartic for log2(1 + f) on [0, 1): its error lies within [−1.9e-4, +0.83e-4]
  // (checked on 4·10⁶ points of [0, 1)). Lowering the result by 2e-4 per unit of log2 makes the guess
  // never exceed the true bin, and fall short of it by one only within 0.4e-3·m/2 bins of a boundary.
  const double log2 = e + f * (1.4385479301484034 + f * (-0.6780894558914803 +
                                                        f * (0.32364630764016955 - 0.08429465580647866 * f)));
  return static_cast<std::int32_t>(halfM * (log2 - 2e-4) + 4096.0) - 4096;  // floor for values above −4096
}

// |x_j − x_l|² and |x_j − x_l| from (xj, yj, zj) to every particle l, for AVX-512, AVX2 and baseline x86-64.
// Defined once, in sweep_density.cpp, which is built without contraction: every clone and every caller
// gets the oracle's d² bits (an inline definition here would be compiled in each including unit with its
// own flags, and the linker would keep one of them for all).
void distancesTo(double xj, double yj, double zj, const double* px, const double* py, const double* pz, std::size_t n,
                 double* d2buf, double* rbuf);

// binGuess of every d² on the grid whose first boundary is 1/√inv0 (m = 2·halfM per octave); in
// sweep_density.cpp as well.
void binGuesses(const double* d2buf, std::size_t n, double inv0, double halfM, std::int32_t* guess);

}  // namespace sphx::detail
