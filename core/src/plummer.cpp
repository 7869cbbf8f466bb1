#include "sphx/plummer.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sphx {

IdList allParticles(std::size_t n) {
  IdList ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<ParticleId>(i);
  return ids;
}

namespace {
void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || std::isnan(value))
    throw std::invalid_argument(std::string(what) + " must be > 0, got " + std::to_string(value));
}
}  // namespace

PlummerModel::PlummerModel(double rc, double mass, double truncation)
    : m_rc(rc), m_mass(mass), m_truncation(truncation), m_rho0(0.0) {
  requirePositive(rc, "r_c");
  requirePositive(mass, "mass");
  requirePositive(truncation, "truncation radius");
  if (!std::isfinite(rc) || !std::isfinite(mass))
    throw std::invalid_argument("r_c and mass must be finite");
  // Untruncated: M∞ = (4π/3) ρ0 rc³. Truncated at r_t, the sphere keeps a fraction f_t of that.
  const double ft = truncated() ? std::pow(massVariable(truncation), 1.5) : 1.0;
  m_rho0 = 3.0 * mass / (4.0 * std::numbers::pi * rc * rc * rc * ft);
}

double PlummerModel::massVariable(double r) const noexcept {
  return r * r / (r * r + m_rc * m_rc);
}

double PlummerModel::density(double r) const noexcept {
  if (r > m_truncation) return 0.0;
  const double s = 1.0 + (r / m_rc) * (r / m_rc);
  return m_rho0 / (s * s * std::sqrt(s));  // eq. (12), s^(5/2) = s² √s
}

Vec3 PlummerModel::densityGradient(const Vec3& x) const noexcept {
  const double r2 = x.squaredNorm();
  if (std::sqrt(r2) > m_truncation) return Vec3::Zero();
  return (-5.0 * density(std::sqrt(r2)) / (m_rc * m_rc + r2)) * x;
}

double PlummerModel::enclosedMass(double r) const noexcept {
  const double rr = std::fmin(r, m_truncation);
  if (std::isinf(rr)) return m_mass;
  const double f = massVariable(rr);
  return 4.0 / 3.0 * std::numbers::pi * m_rho0 * m_rc * m_rc * m_rc * f * std::sqrt(f);
}

}  // namespace sphx
