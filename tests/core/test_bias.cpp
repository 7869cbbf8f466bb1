// Sect. 4: the smoothed integrals behind the Monte-Carlo and SPH averages, and the Monte-Carlo
// estimate eq. (14) averaging to the smoothed exact field.
#include <gtest/gtest.h>

#include <cmath>

#include "sphx/bias.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

// W integrates to 1 and is even, so the smoothed field tends to the field as h → 0, with an O(h²) error.
TEST(Bias, SmoothedFieldTendsToTheExactFieldAsHVanishes) {
  const PlummerModel model(0.25);
  const Polytrope eos{5.0 / 3.0, 1.0};
  const Vec3 x(0.2, -0.1, 0.15);
  const Vec3 e = exactPressureField(model, eos, x);
  const double err1 = (smoothedExactField(model, eos, x, 1e-2) - e).norm() / e.norm();
  const double err2 = (smoothedExactField(model, eos, x, 5e-3) - e).norm() / e.norm();
  EXPECT_LT(err2, 1e-3);
  EXPECT_NEAR(err1 / err2, 4.0, 0.2);  // second order in h
}

// A = P/ρ² is constant for γ = 2, so the integrand of eq. (15) vanishes everywhere.
TEST(Bias, Eq15VanishesForPressureProportionalToRhoSquared) {
  const PlummerModel model(0.5);
  const Vec3 x(0.3, 0.2, -0.4);
  EXPECT_EQ(sphBiasEq15(model, Polytrope{2.0, 3.0}, x, 0.1).norm(), 0.0);
  EXPECT_GT(sphBiasEq15(model, Polytrope{5.0 / 3.0, 1.0}, x, 0.1).norm(), 0.0);
}

// eq. (14) is an unbiased estimate of S = ∫ (∇P/ρ) W: over independent samples its mean lies within
// four standard errors of S in every component.
TEST(Bias, MonteCarloAveragesToTheSmoothedField) {
  const PlummerModel model(0.25);
  const Polytrope eos{5.0 / 3.0, 1.0};
  const double h = 0.1;
  Positions at(3, 1);
  at.col(0) = Vec3(0.25, 0.0, 0.0);
  const Vec3 s = smoothedExactField(model, eos, at.col(0), h);
  constexpr int kSamples = 40;
  Vec3 sum = Vec3::Zero(), sum2 = Vec3::Zero();
  for (int k = 0; k < kSamples; ++k) {
    const ParticleSet ps = ParticleSet::equalMass(samplePlummer(model, 2000, 500 + k));
    const Vec3 m = monteCarloField(ps, model, eos, h, at).col(0);
    sum += m;
    sum2 += m.cwiseProduct(m);
  }
  const Vec3 mean = sum / kSamples;
  const Vec3 se = ((sum2 / kSamples - mean.cwiseProduct(mean)) / (kSamples - 1)).cwiseSqrt();
  for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(mean[c] - s[c]), 4.0 * se[c] + 1e-12 * s.norm()) << c;
}

}  // namespace
}  // namespace sphx
