// The whole stability grid (as `sphx reproduce` runs it, N up to 10⁶) as tests: on every case every output is finite or flagged, and the
// double sums agree with their long double recomputation within the rounding bound of a sum, stated
// here: |Σ̂ − Σ| / |Σ| ≤ c (N_n + 16)(1 + |γ − 2|) ε κ, with κ = Σ|t| / |Σ t| the condition of the sum
// (N_n ε for the summation and for each density of eq. (4), amplified by |γ − 2| through ρ^(γ−2),
// 16 ε for forming one term), c = 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sphx/errors.hpp"
#include "oracle/brute_force.hpp"
#include "sphx/sampler.hpp"
#include "sphx/stability.hpp"

namespace sphx {
namespace {

double bound(const PrecisionCheck& p, double gamma) {
  const double eps = std::numeric_limits<double>::epsilon();
  return 2.0 * (p.nNgb + 16.0) * (1.0 + std::abs(gamma - 2.0)) * eps * std::max(p.condition, 1.0);
}

class Grid : public ::testing::TestWithParam<StabilityCase> {};

TEST_P(Grid, FiniteOrFlaggedAndWithinTheRoundingBound) {
  const StabilityResult r = runStabilityCase(GetParam());
  EXPECT_TRUE(r.allFiniteOrFlagged);
  ASSERT_EQ(r.probes.size(), 3U);
  for (const PrecisionCheck& p : r.probes) {
    SCOPED_TRACE("particle " + std::to_string(p.id) + " at r = " + std::to_string(p.r));
    EXPECT_TRUE(p.finite);
    EXPECT_LE(p.relEstimator, bound(p, GetParam().gamma));
    EXPECT_LE(p.relNaive, bound(p, GetParam().gamma));
    EXPECT_LE(p.relCompensated, bound(p, GetParam().gamma));
  }
}

INSTANTIATE_TEST_SUITE_P(Stability, Grid, ::testing::ValuesIn(stabilityGrid(false)),
                         [](const ::testing::TestParamInfo<StabilityCase>& i) { return "case" + std::to_string(i.index); });

StabilityCase named(const std::string& name) {
  for (const StabilityCase& c : stabilityGrid(true))
    if (c.name == name) return c;
  throw std::logic_error("no stability case " + name);
}

TEST(StabilityCases, NoNeighboursGivesAZeroEstimateThatIsFlagged) {
  const StabilityResult r = runStabilityCase(named("h -> 0 (no neighbours)"));
  for (const PrecisionCheck& p : r.probes) {
    EXPECT_EQ(p.nNgb, 0U);
    EXPECT_NE(p.flags & kZeroEstimate, 0U);
  }
}

TEST(StabilityCases, AParticleAtTheCentreHasAnUndefinedRelativeErrorThatIsFlagged) {
  const StabilityResult r = runStabilityCase(named("a particle exactly at the centre"));
  EXPECT_EQ(r.probes.front().r, 0.0);
  EXPECT_NE(r.probes.front().flags & kExactZero, 0U);
}

// The largest separation in units of h, v_max = 2 max|x| / h: the kernel's next term after the
// constant gradient weight is O(v) (the v³ of eq. (2)), so it sets the tolerances below.
double vMax(const StabilityCase& c) {
  const Positions x = samplePlummer(PlummerModel(c.rc), c.n, c.seed);
  return 2.0 * x.colwise().norm().maxCoeff() / (c.hOverRc * c.rc);
}

// eq. (8): as h → ∞ the SPH field goes as h^(1−3γ), so it vanishes for γ > 1/3 and grows below. Four
// times the h must scale |SPH| by 4^(1−3γ), up to the O(v_max) corrections of the kernel.
TEST(StabilityCases, TheLargeHLimitFollowsTheAnalyticPowerOfH) {
  for (const char* name : {"h -> infinity", "h -> infinity, gamma = 0.5", "h -> infinity, gamma = 0.3"}) {
    SCOPED_TRACE(name);
    StabilityCase c = named(name);
    const double r1 = runStabilityCase(c).limitRatio, tol = 2.0 * vMax(c);
    c.hOverRc *= 4.0;
    const double r4 = runStabilityCase(c).limitRatio;
    const double expected = std::pow(4.0, 1.0 - 3.0 * c.gamma);
    EXPECT_NEAR(r4 / r1, expected, tol * expected);
  }
  EXPECT_GT(runStabilityCase(named("h -> infinity, gamma = 0.3")).limitRatio, 1.0);  // no limit below 1/3
}

// The condition Σ|t_j| / |Σ t_j| of eq. (3)'s terms at the particle nearest the centre, recomputed from
// the brute-force oracle's densities (every pair, no tree) and kernel: the two agree to the rounding
// of the sums, about 2 (N + 16) ε κ relative. At h → ∞ the separations cancel: κ is large.
TEST(StabilityCases, TheConditionAtLargeHMatchesTheOracleTerms) {
  const StabilityCase c = named("h -> infinity");
  const StabilityResult r = runStabilityCase(c);
  const Positions x = samplePlummer(PlummerModel(c.rc), c.n, c.seed);
  const Eigen::VectorXd m = Eigen::VectorXd::Constant(x.cols(), 1.0 / static_cast<double>(x.cols()));
  const double h = c.hOverRc * c.rc;
  const std::vector<double> rho = oracle::density(x, m, std::vector<double>(c.n, h));
  const auto a = [&](std::size_t j) { return std::pow(rho[j], c.gamma - 2.0); };  // P/ρ² with K = 1
  const std::size_t i = r.probes.front().id;
  double sumAbs = 0.0;
  Vec3 sum = Vec3::Zero();
  for (std::size_t j = 0; j < c.n; ++j) {
    const Vec3 d = x.col(static_cast<Eigen::Index>(i)) - x.col(static_cast<Eigen::Index>(j));
    if (d.norm() == 0.0) continue;
    const Vec3 t = m[static_cast<Eigen::Index>(j)] * (a(i) + a(j)) * oracle::kernelDwdr(d.norm(), h) / d.norm() * d;
    sumAbs += t.norm();
    sum += t;
  }
  const double expected = sumAbs / sum.norm();
  EXPECT_GT(expected, 10.0);
  EXPECT_NEAR(r.centreCondition, expected,
              2.0 * (static_cast<double>(c.n) + 16.0) * std::numeric_limits<double>::epsilon() * expected * expected);
  EXPECT_LE(r.worstRelCompensated, r.worstRelNaive + 4 * std::numeric_limits<double>::epsilon());
}

}  // namespace
}  // namespace sphx

namespace sphx {
namespace {

// The stiff and extreme cases with every kernel: finite or flagged, and the double sums within the
// rounding bound of the long double reference (the same template in long double).
class KernelStability : public ::testing::TestWithParam<KernelKind> {};

TEST_P(KernelStability, StiffAndExtremeCasesAreFiniteOrFlagged) {
  for (const std::string& name : {std::string("gamma = 5"), std::string("gamma = 0.3"), std::string("r_c = 0.01"),
                                  std::string("a particle exactly at the centre"),
                                  std::string("coincident particles (10 on one point)"),
                                  std::string("an outlier at r = 1000 r_c")}) {
    StabilityCase c = named(name);
    c.kernel = GetParam();
    const StabilityResult r = runStabilityCase(c);
    SCOPED_TRACE(name + ", " + kernelName(c.kernel));
    EXPECT_TRUE(r.allFiniteOrFlagged);
    for (const PrecisionCheck& p : r.probes) {
      EXPECT_TRUE(p.finite);
      EXPECT_LE(p.relEstimator, bound(p, c.gamma));
      EXPECT_LE(p.relNaive, bound(p, c.gamma));
    }
    // The kernel is the one asked for: the B-splines of wider support count more neighbours at one h.
    if (c.kernel == KernelKind::M5 || c.kernel == KernelKind::M6) {
      StabilityCase m4 = c;
      m4.kernel = KernelKind::M4;
      EXPECT_GT(r.probes[1].nNgb, runStabilityCase(m4).probes[1].nNgb);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, KernelStability, ::testing::ValuesIn(kKernelKinds), [](const auto& i) {
  std::string s = kernelName(i.param);
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
});

}  // namespace
}  // namespace sphx
