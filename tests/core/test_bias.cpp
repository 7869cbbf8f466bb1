// Sect. 4: the smoothed integrals behind the Monte-Carlo and SPH averages, and the Monte-Carlo
// estimate eq. (14) averaging to the smoothed exact field.
#include <gtest/gtest.h>

#include <cmath>

#include "oracle/brute_force.hpp"
#include "sphx/bias.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

// The paper's sphere and a point inside its core.
const PlummerModel kModel(0.25);
const Polytrope kEos{5.0 / 3.0, 1.0};
const Vec3 kX(0.2, -0.1, 0.15);

// W integrates to 1 and is even, so the smoothed field tends to the field as h → 0, with an O(h²) error.
TEST(Bias, SmoothedFieldTendsToTheExactFieldAsHVanishes) {
  const Vec3 e = exactPressureField(kModel, kEos, kX);
  const double err1 = (smoothedExactField(kModel, kEos, kX, 1e-2) - e).norm() / e.norm();
  const double err2 = (smoothedExactField(kModel, kEos, kX, 5e-3) - e).norm() / e.norm();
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

// Every kernel's smoothed exact field against an independent quadrature: a midpoint sum over a Cartesian
// grid of the support with the oracle's own kernel (written again from each kernel's definition), which
// shares neither the quadrature nor the kernel code with the Gauss–Legendre integral.
TEST(Bias, EveryKernelsSmoothedFieldMatchesACartesianQuadrature) {
  const double h = 0.08;
  for (const KernelKind kernel : kKernelKinds) {
    const double reach = oracle::supportOf(kernel) * h;
    constexpr int kCells = 70;
    const double step = 2.0 * reach / kCells;
    Vec3 sum = Vec3::Zero();
    for (int i = 0; i < kCells; ++i)
      for (int j = 0; j < kCells; ++j)
        for (int k = 0; k < kCells; ++k) {
          const Vec3 d(-reach + (i + 0.5) * step, -reach + (j + 0.5) * step, -reach + (k + 0.5) * step);
          const double w = oracle::kernelW(kernel, d.norm(), h);
          if (w > 0.0) sum += w * exactPressureField(kModel, kEos, Vec3(kX + d));
        }
    sum *= step * step * step;
    const Vec3 s = smoothedExactField(kModel, kEos, kX, h, kernel);
    EXPECT_LT((s - sum).norm() / s.norm(), 2e-3) << kernelName(kernel);
    // and it differs from the cubic spline's where the kernels differ (not the same integral)
    if (kernel != KernelKind::M4) {
      EXPECT_GT((s - smoothedExactField(kModel, kEos, kX, h)).norm() / s.norm(), 1e-3) << kernelName(kernel);
    }
  }
}

// eq. (15)'s bias vanishes for P ∝ ρ² (A constant) with every kernel.
TEST(Bias, Eq15VanishesForPressureProportionalToRhoSquaredWithEveryKernel) {
  const Polytrope stiff{2.0, 1.0};
  for (const KernelKind kernel : kKernelKinds) {
    EXPECT_LT(sphBiasEq15(kModel, stiff, kX, 0.1, kernel).norm(), 1e-12 * exactPressureField(kModel, stiff, kX).norm())
        << kernelName(kernel);
    EXPECT_GT(sphBiasEq15(kModel, kEos, kX, 0.1, kernel).norm(), 0.0) << kernelName(kernel);
  }
}

}  // namespace
}  // namespace sphx
