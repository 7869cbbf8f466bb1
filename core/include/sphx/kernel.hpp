#pragma once
// Smoothing kernels. A kernel is a type that carries its own constants, so the estimator loops are
// templates over it and a new kernel needs no change to them.
#include <array>
#include <concepts>
#include <cstdint>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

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

// The kernels: eq. (2)'s M4 and those of modern SPH (issue 14), each W = σ f(v)/h³ with v = r/h, support ζh, and f a
// polynomial on each piece. Each shape gives f, f' and f'(v)/v (the form the vector loops use; on the
// innermost piece it is written out so that it has no 1/v), the piece boundaries, σ and 1/σ.
//   M5, the quartic B-spline (ζ = 2.5, σ = 1/(20π)): (5/2 − v)⁴ − 5(3/2 − v)⁴ + 10(1/2 − v)⁴, each term
//     only while its bracket is positive; on v < 1/2 that is 115/8 − 15v² + 6v⁴.
//   M6, the quintic B-spline (ζ = 3, σ = 1/(120π)): (3 − v)⁵ − 6(2 − v)⁵ + 15(1 − v)⁵; on v < 1,
//     66 − 60v² + 30v⁴ − 10v⁵.
//   Wendland C2, C4, C6 with support 2h (t = 1 − v/2; Dehnen & Aly 2012, table 1, with x = v/2):
//     C2: t⁴(1 + 2v),                 σ = 21/(16π),     f'/v = −5 t³;
//     C4: t⁶(1 + 3v + 35v²/12),       σ = 495/(256π),   f'/v = −(7/3) t⁵ (2 + 5v);
//     C6: t⁸(1 + 4v + 25v²/4 + 4v³),  σ = 1365/(512π),  f'/v = −(11/4) t⁷ (2 + 7v + 8v²).
// Every σ is 1/(4π ∫₀^ζ f(v) v² dv), checked in the tests by quadrature.
template <class Shape>
struct PiecewiseKernel : Shape {
  static KernelValue evaluate(double r, double h) noexcept {
    const auto [w, dwdr] = evaluateAs<double>(r, h);
    return {w, dwdr};
  }
  template <class Real>
  static std::array<Real, 2> evaluateAs(Real r, Real h) noexcept {
    const Real hinv = Real(1) / h;
    const Real v = r * hinv;
    if (!(v < Real(Shape::kSupport))) return {Real(0), Real(0)};
    const Real n3 = Real(Shape::kNorm) * hinv * hinv * hinv;
    return {n3 * Shape::template f<Real>(v), n3 * hinv * Shape::template fPrime<Real>(v)};
  }
};

namespace shape {

// The M4 cubic spline of eq. (2), 3-D normalisation 1/(π h³), support 2h, v = r/h:
//   W = 1/(π h³) · { 1 − 3v²/2 + 3v³/4  (0 ≤ v ≤ 1);  (2 − v)³/4  (1 ≤ v ≤ 2);  0 }.
struct M4 {
  static constexpr double kSupport = 2.0;
  static constexpr double kNorm = std::numbers::inv_pi;
  static constexpr double kInvNorm = std::numbers::pi;
  static constexpr std::array<double, 1> kBreaks = {1.0};
  template <class Real>
  static Real f(Real v) noexcept {
    const Real t = Real(2) - v;
    return v < Real(1) ? Real(1) - v * v * (Real(1.5) - Real(0.75) * v) : Real(0.25) * t * t * t;
  }
  template <class Real>
  static Real fPrime(Real v) noexcept {
    const Real t = Real(2) - v;
    return v < Real(1) ? v * (Real(-3) + Real(2.25) * v) : Real(-0.75) * t * t;
  }
};

struct M5 {
  static constexpr double kSupport = 2.5;
  static constexpr double kNorm = std::numbers::inv_pi / 20.0;
  static constexpr double kInvNorm = 20.0 * std::numbers::pi;
  static constexpr std::array<double, 2> kBreaks = {0.5, 1.5};
  template <class Real>
  static Real f(Real v) noexcept {
    const Real a = Real(2.5) - v, b = Real(1.5) - v;
    if (v < Real(0.5)) return Real(115.0 / 8.0) + v * v * (Real(-15) + Real(6) * v * v);
    if (v < Real(1.5)) return a * a * a * a - Real(5) * (b * b * b * b);
    return a * a * a * a;
  }
  template <class Real>
  static Real gOverV(Real v) noexcept {  // f'(v)/v
    const Real a = Real(2.5) - v, b = Real(1.5) - v;
    if (v < Real(0.5)) return Real(-30) + Real(24) * v * v;
    if (v < Real(1.5)) return (Real(-4) * (a * a * a) + Real(20) * (b * b * b)) / v;
    return Real(-4) * (a * a * a) / v;
  }
  template <class Real>
  static Real fPrime(Real v) noexcept {
    const Real a = Real(2.5) - v, b = Real(1.5) - v;
    if (v < Real(0.5)) return v * (Real(-30) + Real(24) * v * v);
    if (v < Real(1.5)) return Real(-4) * (a * a * a) + Real(20) * (b * b * b);
    return Real(-4) * (a * a * a);
  }
};

struct M6 {
  static constexpr double kSupport = 3.0;
  static constexpr double kNorm = std::numbers::inv_pi / 120.0;
  static constexpr double kInvNorm = 120.0 * std::numbers::pi;
  static constexpr std::array<double, 2> kBreaks = {1.0, 2.0};
  template <class Real>
  static Real f(Real v) noexcept {
    const Real a = Real(3) - v, b = Real(2) - v;
    const Real u = v * v;
    if (v < Real(1)) return Real(66) + u * (Real(-60) + u * (Real(30) - Real(10) * v));
    if (v < Real(2)) return a * a * a * a * a - Real(6) * (b * b * b * b * b);
    return a * a * a * a * a;
  }
  template <class Real>
  static Real gOverV(Real v) noexcept {
    const Real a = Real(3) - v, b = Real(2) - v;
    if (v < Real(1)) return Real(-120) + v * v * (Real(120) - Real(50) * v);
    if (v < Real(2)) return (Real(-5) * (a * a * a * a) + Real(30) * (b * b * b * b)) / v;
    return Real(-5) * (a * a * a * a) / v;
  }
  template <class Real>
  static Real fPrime(Real v) noexcept {
    const Real a = Real(3) - v, b = Real(2) - v;
    if (v < Real(1)) return v * (Real(-120) + v * v * (Real(120) - Real(50) * v));
    if (v < Real(2)) return Real(-5) * (a * a * a * a) + Real(30) * (b * b * b * b);
    return Real(-5) * (a * a * a * a);
  }
};

// One piece, support 2h; f' = v (f'/v).
template <class Shape>
struct Wendland {
  static constexpr double kSupport = 2.0;
  static constexpr std::array<double, 0> kBreaks = {};
  template <class Real>
  static Real fPrime(Real v) noexcept {
    return v * Shape::gOverV(v);
  }
};

struct WendlandC2 : Wendland<WendlandC2> {
  static constexpr double kNorm = 21.0 / 16.0 * std::numbers::inv_pi;
  static constexpr double kInvNorm = 16.0 / 21.0 * std::numbers::pi;
  template <class Real>
  static Real f(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v, t2 = t * t;
    return t2 * t2 * (Real(1) + Real(2) * v);
  }
  template <class Real>
  static Real gOverV(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v;
    return Real(-5) * (t * t * t);
  }
};

struct WendlandC4 : Wendland<WendlandC4> {
  static constexpr double kNorm = 495.0 / 256.0 * std::numbers::inv_pi;
  static constexpr double kInvNorm = 256.0 / 495.0 * std::numbers::pi;
  template <class Real>
  static Real f(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v, t2 = t * t;
    return t2 * t2 * t2 * (Real(1) + v * (Real(3) + Real(35.0 / 12.0) * v));
  }
  template <class Real>
  static Real gOverV(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v, t2 = t * t;
    return Real(-7.0 / 3.0) * (t2 * t2 * t) * (Real(2) + Real(5) * v);
  }
};

struct WendlandC6 : Wendland<WendlandC6> {
  static constexpr double kNorm = 1365.0 / 512.0 * std::numbers::inv_pi;
  static constexpr double kInvNorm = 512.0 / 1365.0 * std::numbers::pi;
  template <class Real>
  static Real f(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v, t2 = t * t, t4 = t2 * t2;
    return t4 * t4 * (Real(1) + v * (Real(4) + v * (Real(6.25) + Real(4) * v)));
  }
  template <class Real>
  static Real gOverV(Real v) noexcept {
    const Real t = Real(1) - Real(0.5) * v, t2 = t * t, t4 = t2 * t2;
    return Real(-2.75) * (t4 * t2 * t) * (Real(2) + v * (Real(7) + Real(8) * v));
  }
};

}  // namespace shape

using CubicSpline = PiecewiseKernel<shape::M4>;
using QuarticSpline = PiecewiseKernel<shape::M5>;
using QuinticSpline = PiecewiseKernel<shape::M6>;
using WendlandC2Kernel = PiecewiseKernel<shape::WendlandC2>;
using WendlandC4Kernel = PiecewiseKernel<shape::WendlandC4>;
using WendlandC6Kernel = PiecewiseKernel<shape::WendlandC6>;

// The kernel as a value chosen at run time (the CLI's --kernel NAME).
enum class KernelKind : std::uint8_t { M4, M5, M6, WendlandC2, WendlandC4, WendlandC6 };
inline constexpr std::array<KernelKind, 6> kKernelKinds = {KernelKind::M4,         KernelKind::M5,
                                                          KernelKind::M6,         KernelKind::WendlandC2,
                                                          KernelKind::WendlandC4, KernelKind::WendlandC6};
std::string kernelName(KernelKind k);   // "m4", "m5", "m6", "wendland-c2", "wendland-c4", "wendland-c6"
std::string kernelNames();              // the names, comma-separated
// Throws std::invalid_argument naming the unknown name and listing the names.
KernelKind parseKernel(const std::string& name);

// f(kernel type) with the kernel's type as a value argument: the way from a run-time choice into the
// templates.
template <class F>
decltype(auto) withKernel(KernelKind k, F&& f) {
  switch (k) {
    case KernelKind::M5: return f(QuarticSpline{});
    case KernelKind::M6: return f(QuinticSpline{});
    case KernelKind::WendlandC2: return f(WendlandC2Kernel{});
    case KernelKind::WendlandC4: return f(WendlandC4Kernel{});
    case KernelKind::WendlandC6: return f(WendlandC6Kernel{});
    case KernelKind::M4: break;
  }
  return f(CubicSpline{});
}

// The KernelKind of a kernel type.
template <class K>
constexpr KernelKind kernelKindOf() noexcept {
  if constexpr (std::is_same_v<K, QuarticSpline>) return KernelKind::M5;
  else if constexpr (std::is_same_v<K, QuinticSpline>) return KernelKind::M6;
  else if constexpr (std::is_same_v<K, WendlandC2Kernel>) return KernelKind::WendlandC2;
  else if constexpr (std::is_same_v<K, WendlandC4Kernel>) return KernelKind::WendlandC4;
  else if constexpr (std::is_same_v<K, WendlandC6Kernel>) return KernelKind::WendlandC6;
  else return KernelKind::M4;
}

// The shape f of a kernel as polynomials in v = r/h, one per piece [lo, hi) (the last ends at the
// support): f(v) = Σ_p c[p] v^p there. Expanded from the definitions (the B-splines' truncated-power sums,
// the Wendland kernels' (1 − v/2)ⁿ P(v)), for what sums moments Σ m r^p (the sweep's density table).
struct KernelPiece {
  double lo, hi;
  std::vector<double> c;
};
// aboutMiddle: the same pieces as polynomials in v − (lo + hi)/2, expanded from the definitions directly
// (never shifted from the coefficients above, whose rounding the shift would amplify).
std::vector<KernelPiece> kernelPieces(KernelKind k, bool aboutMiddle = false);

// The support ζ (in units of h), σ and 1/σ of W = σ f(r/h)/h³, and f(0), of a kernel chosen at run time.
struct KernelConstants {
  double support, norm, invNorm, f0;
};
KernelConstants kernelConstants(KernelKind k);
// The inner boundaries of the pieces, in units of h (M4: 1; M5: 0.5, 1.5; M6: 1, 2; Wendland: none).
std::vector<double> kernelBreaks(KernelKind k);

// ∇_i W(r_i − r_j, h) for d = r_i − r_j: (∂W/∂r) d / |d|, and exactly 0 at d = 0 (coincident particles).
template <SmoothingKernel K>
Vec3 kernelGradient(const Vec3& d, double h) noexcept {
  const double r = d.norm();
  if (r == 0.0) return Vec3::Zero();
  return (K::evaluate(r, h).dwdr / r) * d;
}

}  // namespace sphx
