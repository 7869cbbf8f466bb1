// The limits of eq. (8) and the particle at the centre.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

ParticleSet sample(std::size_t n) { return ParticleSet::equalMass(samplePlummer(PlummerModel(0.25), n, 31), 1.0); }

double minimumSeparation(const Positions& x) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (Eigen::Index j = i + 1; j < x.cols(); ++j) best = std::min(best, (x.col(i) - x.col(j)).norm());
  return best;
}

// h → 0: once 2h is below the smallest separation no neighbour is left; the sum is exactly 0 and
// flagged, and ρ_i is the self term m/(π h³).
TEST(Limits, SmallHLeavesNoNeighbours) {
  const ParticleSet ps = sample(400);
  const PlummerModel model(0.25);
  const double h = 0.49 * minimumSeparation(ps.positions());
  const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, UniformH{h}, allParticles(ps.size()));
  for (std::size_t k = 0; k < ps.size(); ++k) {
    EXPECT_EQ(f.neighbours[k], 0U);
    EXPECT_EQ(f.field.col(static_cast<Eigen::Index>(k)), Vec3::Zero());
    EXPECT_DOUBLE_EQ(f.rho[k], ps.masses()[0] / (std::numbers::pi * h * h * h));
    const ErrorTerms t = decomposeError(exactPressureField(model, Polytrope{5.0 / 3.0}, ps.positions().col(f.ids[k])),
                                        f.field.col(static_cast<Eigen::Index>(k)));
    EXPECT_EQ(t.flags, kZeroEstimate);
  }
}

// h → ∞: every pair has v = r/h ≪ 1, so ρ → M/(π h³), P/ρ² → K ρ^(γ−2) for all, ∂W/∂r → −3r/(π h⁵), and
//   (∇P/ρ)_i → −(6K/(π h⁵)) (M/(π h³))^(γ−2) M (r_i − r_cm),
// which is O(h^(1−3γ)): it vanishes for γ > 1/3, so in particular for the paper's γ > 2/3.
// The neglected terms are O(v), so at R/h ~ 1e-6 the match is to ~1e-5.
TEST(Limits, LargeHFollowsTheAnalyticAsymptote) {
  const ParticleSet ps = sample(300);
  const PositionsView x = ps.positions();
  const double extent = (x.colwise() - x.rowwise().mean()).colwise().norm().maxCoeff();
  const Vec3 rcm = x.rowwise().mean();  // equal masses
  const double mass = 1.0;
  for (const double gamma : {0.7, 1.4, 5.0 / 3.0, 2.0, 3.0}) {
    double previous = INFINITY;
    for (const double factor : {1e6, 1e7}) {
      const double h = factor * extent;
      const FieldEstimate f = sphPressureField(ps, Polytrope{gamma}, UniformH{h}, {0, 1, 2, 150, 299});
      const double rho = mass / (std::numbers::pi * h * h * h);
      const double coeff = -6.0 / (std::numbers::pi * std::pow(h, 5)) * std::pow(rho, gamma - 2.0) * mass;
      for (std::size_t k = 0; k < f.ids.size(); ++k) {
        EXPECT_NEAR(f.rho[k] / rho, 1.0, 1e-10);
        const Vec3 expected = coeff * (x.col(f.ids[k]) - rcm);
        EXPECT_LT((f.field.col(static_cast<Eigen::Index>(k)) - expected).norm(), 1e-5 * expected.norm())
            << "gamma " << gamma << " h " << h;
      }
      const double size = f.field.col(0).norm();
      EXPECT_LT(size, previous);
      // Ten times larger h: the field shrinks by 10^(1−3γ).
      if (std::isfinite(previous)) {
        EXPECT_NEAR(size / previous, std::pow(10.0, 1.0 - 3.0 * gamma), 1e-4 * size / previous);
      }
      previous = size;
    }
  }
}

TEST(Limits, ParticleAtTheCentreIsFlaggedNotNan) {
  Positions x = samplePlummer(PlummerModel(0.25), 500, 32);
  x.col(0) = Vec3::Zero();
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  const Polytrope eos{5.0 / 3.0};
  const FieldEstimate f = sphPressureField(ps, eos, UniformH{0.1}, {0});
  EXPECT_TRUE(f.field.allFinite());
  const ErrorTerms t = decomposeError(exactPressureField(PlummerModel(0.25), eos, Vec3::Zero()), f.field.col(0));
  EXPECT_TRUE((t.flags & kExactZero) != 0U);
  EXPECT_TRUE(std::isnan(t.eR));
}

}  // namespace
}  // namespace sphx
