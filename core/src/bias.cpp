#include "sphx/bias.hpp"

#include <boost/math/quadrature/gauss.hpp>
#include <cmath>
#include <numbers>
#include <vector>

namespace sphx {

namespace {

// ∫ f(r') W(|x − r'|, h) d³r' over the kernel's support, f a Vec3-valued smooth function: Gauss–Legendre in
// s on each of the kernel's pieces [β_i h, β_(i+1) h) (where W is a polynomial), in μ = cos θ, and the
// trapezoidal rule in φ.
template <class Kernel, class F>
Vec3 convolve(const Vec3& x, double h, F&& f) {
  using Radial = boost::math::quadrature::gauss<double, 16>;
  using Polar = boost::math::quadrature::gauss<double, 20>;
  constexpr int kAzimuth = 40;  // the trapezoidal rule is spectrally accurate for periodic φ
  Vec3 sum = Vec3::Zero();
  const auto& ra = Radial::abscissa();
  const auto& rw = Radial::weights();
  const auto& pa = Polar::abscissa();
  const auto& pw = Polar::weights();
  std::vector<double> edges{0.0};
  for (const double b : Kernel::kBreaks) edges.push_back(b * h);
  edges.push_back(Kernel::kSupport * h);
  for (std::size_t piece = 0; piece + 1 < edges.size(); ++piece) {
    const double lo = edges[piece], half = 0.5 * (edges[piece + 1] - lo), mid = lo + half;
    for (std::size_t a = 0; a < ra.size(); ++a)
      for (const double sign : {-1.0, 1.0}) {
        if (a == 0 && sign > 0 && ra[0] == 0.0) continue;  // the node at 0 is counted once
        const double s = mid + sign * half * ra[a];
        const double ws = half * rw[a] * s * s * Kernel::evaluate(s, h).w;
        for (std::size_t b = 0; b < pa.size(); ++b)
          for (const double sb : {-1.0, 1.0}) {
            if (b == 0 && sb > 0 && pa[0] == 0.0) continue;
            const double mu = sb * pa[b];
            const double sinT = std::sqrt(1.0 - mu * mu);
            for (int k = 0; k < kAzimuth; ++k) {
              const double phi = 2.0 * std::numbers::pi * k / kAzimuth;
              const Vec3 n(sinT * std::cos(phi), sinT * std::sin(phi), mu);
              sum += (ws * pw[b] * (2.0 * std::numbers::pi / kAzimuth)) * f(Vec3(x + s * n));
            }
          }
      }
  }
  return sum;
}

}  // namespace

Vec3 smoothedExactField(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h, KernelKind kernel) {
  return withKernel(kernel, [&]<class K>(K) {
    return convolve<K>(x, h, [&](const Vec3& y) { return exactPressureField(model, eos, y); });
  });
}

Vec3 sphBiasEq15(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h, KernelKind kernel) {
  const double ax = eos.pressureOverRhoSquared(model.density(x.norm()));
  return withKernel(kernel, [&]<class K>(K) {
    return convolve<K>(x, h, [&](const Vec3& y) {
      return Vec3((ax - eos.pressureOverRhoSquared(model.density(y.norm()))) * model.densityGradient(y));
    });
  });
}

Vec3 sphFieldAtPoint(const ParticleSet& ps, const Polytrope& eos, double h, const Vec3& x, KernelKind kernel) {
  return withKernel(kernel, [&]<class K>(K) -> Vec3 {
    std::vector<Neighbour> nb;
    ps.index().withinRadius(x, K::kSupport * h, nb);
    IdList ids;
    double rhoX = 0.0;
    for (const Neighbour& j : nb) {
      ids.push_back(j.index);
      rhoX += ps.masses()[j.index] * K::evaluate(std::sqrt(j.dist2), h).w;  // eq. (4) at x
    }
    if (ids.empty()) return Vec3::Zero();
    const std::vector<double> rho = sphDensity<K>(ps, ids, std::vector<double>(ids.size(), h));  // with self terms
    const double ax = eos.pressureOverRhoSquared(rhoX);
    Vec3 sum = Vec3::Zero();
    for (std::size_t q = 0; q < ids.size(); ++q) {
      const Vec3 d = x - ps.positions().col(static_cast<Eigen::Index>(ids[q]));
      sum += ps.masses()[ids[q]] * (ax + eos.pressureOverRhoSquared(rho[q])) * kernelGradient<K>(d, h);  // eq. (3)
    }
    return sum;
  });
}

}  // namespace sphx
