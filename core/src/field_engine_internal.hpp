#pragma once
// Private to the whole-field engine's two files (field_engine.cpp: the tree and one h for all;
// field_fixed_count.cpp: h for a neighbour count): the cubic spline's vector-friendly pieces and the
// way back from curve order.
#include <cstdint>
#include <vector>

#include "sphx/field_engine.hpp"

namespace sphx::engine {

// The two pieces of eq. (2) without branches, for the vector loops: f(v) for W = f/(π h³), and
// g(v) = f'(v)/v for ∂W/∂r / r = g/(π h⁵). Outside the support the callers mask the value to 0.
inline double splineF(double v) {
  const double t = 2.0 - v;
  const double inner = 1.0 - v * v * (1.5 - 0.75 * v);
  const double outer = 0.25 * t * t * t;
  return v < 1.0 ? inner : outer;
}
inline double splineGOverV(double v) {
  const double t = 2.0 - v;
  const double inner = -3.0 + 2.25 * v;
  const double outer = -0.75 * t * t / (v > 1.0 ? v : 1.0);
  return v < 1.0 ? inner : outer;
}

// Back from curve order to the original order. The writes scatter over the whole array (a cache miss
// each at large N), so the threads share them.
template <class T>
std::vector<T> toOriginalOrder(const BucketTree& tree, const std::vector<T>& sorted) {
  std::vector<T> out(sorted.size());
  const auto n = static_cast<std::ptrdiff_t>(sorted.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t s = 0; s < n; ++s) {
    const auto k = static_cast<std::size_t>(s);
    out[tree.order()[k]] = sorted[k];
  }
  return out;
}

// The engine's results, computed in curve order, in the original order (h already is).
inline WholeField inOriginalOrder(const BucketTree& tree, std::vector<double> h, const std::vector<double>& rho,
                                  const std::vector<std::uint32_t>& count, const std::vector<double>& gx,
                                  const std::vector<double>& gy, const std::vector<double>& gz) {
  WholeField out;
  out.h = std::move(h);
  out.rho = toOriginalOrder(tree, rho);
  out.neighbours = toOriginalOrder(tree, count);
  out.field.resize(3, static_cast<Eigen::Index>(tree.size()));
  const auto n = static_cast<std::ptrdiff_t>(tree.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t s = 0; s < n; ++s) {
    const auto k = static_cast<std::size_t>(s);
    out.field.col(tree.order()[k]) = Vec3(gx[k], gy[k], gz[k]);
  }
  return out;
}

}  // namespace sphx::engine
