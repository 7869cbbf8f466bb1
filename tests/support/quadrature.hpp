#pragma once
// Gauss-Legendre quadrature for the tests: 5 points, exact for polynomials of degree ≤ 9.
#include <array>

namespace sphx::test {

struct GaussLegendre5 {
  static constexpr std::array<double, 5> kNodes = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                                   0.5384693101056831, 0.9061798459386640};
  static constexpr std::array<double, 5> kWeights = {0.2369268850561891, 0.4786286704993665,
                                                     0.5688888888888889, 0.4786286704993665,
                                                     0.2369268850561891};
  // ∫_a^b f(x) dx.
  template <class F>
  static double integrate(F&& f, double a, double b) {
    const double mid = 0.5 * (a + b);
    const double half = 0.5 * (b - a);
    double s = 0.0;
    for (std::size_t i = 0; i < 5; ++i) s += kWeights[i] * f(mid + half * kNodes[i]);
    return half * s;
  }
  // The same over n equal pieces of [a, b].
  template <class F>
  static double composite(F&& f, double a, double b, int n) {
    double s = 0.0;
    for (int k = 0; k < n; ++k) s += integrate(f, a + (b - a) * k / n, a + (b - a) * (k + 1) / n);
    return s;
  }
};

}  // namespace sphx::test
