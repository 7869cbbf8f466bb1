#pragma once
// The Plummer sphere of eq. (12), normalised to a total mass M (inside an optional truncation radius).
#include <limits>

#include "sphx/types.hpp"

namespace sphx {

class PlummerModel {
 public:
  static constexpr double kNoTruncation = std::numeric_limits<double>::infinity();

  // rc > 0, mass > 0, truncation > 0 (kNoTruncation for the paper's untruncated sphere).
  // Throws std::invalid_argument otherwise.
  explicit PlummerModel(double rc, double mass = 1.0, double truncation = kNoTruncation);

  double rc() const noexcept { return m_rc; }
  double mass() const noexcept { return m_mass; }
  double truncation() const noexcept { return m_truncation; }
  bool truncated() const noexcept { return m_truncation < kNoTruncation; }

  // ρ0 such that the mass inside the truncation radius is M: ρ0 = 3M / (4π rc³ f_t), f_t = M(r_t)/M∞.
  double rho0() const noexcept { return m_rho0; }

  // eq. (12): ρ(r) = ρ0 [1 + (r/rc)²]^(-5/2) for r ≤ r_t, 0 outside.
  double density(double r) const noexcept;
  // ∇ρ = −5 ρ(r) x / (rc² + r²), from differentiating eq. (12); 0 outside the truncation radius.
  Vec3 densityGradient(const Vec3& x) const noexcept;
  // Mass inside radius r: M(r) = (4π/3) ρ0 rc³ · r³ / (r² + rc²)^(3/2), capped at M beyond r_t.
  double enclosedMass(double r) const noexcept;
  // q(r) = r² / (r² + rc²) = (M∞(r) / M∞)^(2/3), the untruncated mass fraction to the power 2/3.
  // eq. (13) inverts it in closed form (see sampler.hpp).
  double massVariable(double r) const noexcept;

 private:
  double m_rc;
  double m_mass;
  double m_truncation;
  double m_rho0;
};

}  // namespace sphx
