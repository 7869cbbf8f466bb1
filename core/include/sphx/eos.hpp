#pragma once
// The polytropic gas P = K ρ^γ and the exact pressure field it gives on a Plummer sphere.
#include <cmath>

#include "sphx/plummer.hpp"
#include "sphx/types.hpp"

namespace sphx {

struct Polytrope {
  double gamma = 5.0 / 3.0;
  double K = 1.0;

  double pressure(double rho) const noexcept { return K * std::pow(rho, gamma); }
  // P/ρ² = K ρ^(γ−2), the factor eq. (3) attaches to each particle.
  double pressureOverRhoSquared(double rho) const noexcept { return K * std::pow(rho, gamma - 2.0); }
};

// The exact ∇P/ρ = K γ ρ^(γ−2) ∇ρ at x (eq. (12) differentiated); it points to the centre and is 0 at
// the centre and outside a truncation radius.
inline Vec3 exactPressureField(const PlummerModel& model, const Polytrope& eos, const Vec3& x) {
  const double rho = model.density(x.norm());
  if (rho <= 0.0) return Vec3::Zero();
  return (eos.K * eos.gamma * std::pow(rho, eos.gamma - 2.0)) * model.densityGradient(x);
}

}  // namespace sphx
