#include "sphx/bias.hpp"

#include <boost/math/quadrature/gauss.hpp>
#include <cmath>
#include <numbers>

namespace sphx {

namespace {

// ∫ f(r') W(|x − r'|, h) d³r' over the kernel's support, f a Vec3-valued smooth function.
template <class F>
Vec3 convolve(const Vec3& x, double h, F&& f) {
  using Radial = boost::math::quadrature::gauss<double, 16>;
  using Polar = boost::math::quadrature::gauss<double, 20>;
  constexpr int kAzimuth = 40;  // the trapezoidal rule is spectrally accurate for periodic φ
  Vec3 sum = Vec3::Zero();
  const auto& ra = Radial::abscissa();
  const auto& rw = Radial::weights();
  const auto& pa = Polar::abscissa();
  const auto& pw = Polar::weights();
  for (const double lo : {0.0, h}) {  // the two polynomial pieces of eq. (2): s in [0, h] and [h, 2h]
    const double half = 0.5 * h, mid = lo + half;
    for (std::size_t a = 0; a < ra.size(); ++a)
      for (const double sign : {-1.0, 1.0}) {
        if (a == 0 && sign > 0 && ra[0] == 0.0) continue;  // the node at 0 is counted once
        const double s = mid + sign * half * ra[a];
        const double ws = half * rw[a] * s * s * CubicSpline::evaluate(s, h).w;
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

Vec3 smoothedExactField(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h) {
  return convolve(x, h, [&](const Vec3& y) { return exactPressureField(model, eos, y); });
}

Vec3 sphBiasEq15(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h) {
  const double ax = eos.pressureOverRhoSquared(model.density(x.norm()));
  return convolve(x, h, [&](const Vec3& y) {
    return Vec3((ax - eos.pressureOverRhoSquared(model.density(y.norm()))) * model.densityGradient(y));
  });
}

Vec3 sphFieldAtPoint(const ParticleSet& ps, const Polytrope& eos, double h, const Vec3& x) {
  std::vector<Neighbour> nb;
  ps.index().withinRadius(x, CubicSpline::kSupport * h, nb);
  IdList ids;
  double rhoX = 0.0;
  for (const Neighbour& j : nb) {
    ids.push_back(j.index);
    rhoX += ps.masses()[j.index] * CubicSpline::evaluate(std::sqrt(j.dist2), h).w;  // eq. (4) at x
  }
  if (ids.empty()) return Vec3::Zero();
  const std::vector<double> rho = sphDensity(ps, ids, std::vector<double>(ids.size(), h));
  const double ax = eos.pressureOverRhoSquared(rhoX);
  Vec3 sum = Vec3::Zero();
  for (std::size_t q = 0; q < ids.size(); ++q) {
    const Vec3 d = x - ps.positions().col(static_cast<Eigen::Index>(ids[q]));
    sum += ps.masses()[ids[q]] * (ax + eos.pressureOverRhoSquared(rho[q])) * kernelGradient<CubicSpline>(d, h);  // eq. (3)
  }
  return sum;
}

}  // namespace sphx
