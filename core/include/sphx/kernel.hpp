#pragma once
// Smoothing kernels. A kernel is a type that carries its own constants, so the estimator loops are
// templates over it and a new kernel needs no change to them.
#include <array>
#include <concepts>
#include <numbers>

#include "sphx/types.hpp"

namespace sphx {

struct KernelValue {
  double w;     // W(r, h)
  double dwdr;  // ∂W/∂r
};

template <class K>
concept SmoothingKernel = requires(double r, double h) {
  { K::kSupport } -> std::convertible_to<double>;  // support radius in units of h
  { K::evaluate(r, h) } -> std::same_as<KernelValue>;
};

// The M4 cubic spline of eq. (2), 3-D normalisation 1/(π h³), support 2h, v = r/h:
//   W = 1/(π h³) · { 1 − 3v²/2 + 3v³/4  (0 ≤ v ≤ 1);  (2 − v)³/4  (1 ≤ v ≤ 2);  0 }.
struct CubicSpline {
  static constexpr double kSupport = 2.0;
  static constexpr double kNorm = std::numbers::inv_pi;

  // r ≥ 0, h > 0. Value and radial derivative from one call.
  static KernelValue evaluate(double r, double h) noexcept {
    const auto [w, dwdr] = evaluateAs<double>(r, h);
    return {w, dwdr};
  }
  // The same in any floating type (the extended-precision checks use long double): {W, ∂W/∂r}.
  template <class Real>
  static std::array<Real, 2> evaluateAs(Real r, Real h) noexcept {
    const Real hinv = Real(1) / h;
    const Real v = r * hinv;
    const Real n3 = Real(kNorm) * hinv * hinv * hinv;
    if (v < Real(1)) {
      return {n3 * (Real(1) - v * v * (Real(1.5) - Real(0.75) * v)), n3 * hinv * v * (Real(-3) + Real(2.25) * v)};
    }
    if (v < Real(2)) {
      const Real t = Real(2) - v;
      return {n3 * Real(0.25) * t * t * t, n3 * hinv * (Real(-0.75) * t * t)};
    }
    return {Real(0), Real(0)};
  }
};

// ∇_i W(r_i − r_j, h) for d = r_i − r_j: (∂W/∂r) d / |d|, and exactly 0 at d = 0 (coincident particles).
template <SmoothingKernel K>
Vec3 kernelGradient(const Vec3& d, double h) noexcept {
  const double r = d.norm();
  if (r == 0.0) return Vec3::Zero();
  return (K::evaluate(r, h).dwdr / r) * d;
}

}  // namespace sphx
