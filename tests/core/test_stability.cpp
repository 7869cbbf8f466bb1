// The whole stability grid (as `sphx reproduce` runs it, N up to 10⁶) as tests: on every case every output is finite or flagged, and the
// double sums agree with their long double recomputation within the rounding bound of a sum, stated
// here: |Σ̂ − Σ| / |Σ| ≤ c (N_n + 16)(1 + |γ − 2|) ε κ, with κ = Σ|t| / |Σ t| the condition of the sum
// (N_n ε for the summation and for each density of eq. (4), amplified by |γ − 2| through ρ^(γ−2),
// 16 ε for forming one term), c = 2.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sphx/errors.hpp"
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

// eq. (8): as h → ∞ the SPH field falls as h^(1−3γ), so it vanishes for γ > 1/3 and grows below.
TEST(StabilityCases, TheLargeHLimitHoldsAboveOneThirdAndFailsBelow) {
  EXPECT_LT(runStabilityCase(named("h -> infinity")).limitRatio, 1e-10);           // γ = 5/3: h^−4
  EXPECT_LT(runStabilityCase(named("h -> infinity, gamma = 0.5")).limitRatio, 0.1);  // h^−0.5: slowly
  EXPECT_GT(runStabilityCase(named("h -> infinity, gamma = 0.3")).limitRatio, 1.0);  // h^+0.1: no limit
}

// The compensated sum is never worse than the plain one by more than rounding of the result, and the
// long double reference is the same sum: a case with cancellation shows a large condition.
TEST(StabilityCases, CancellationAtLargeHIsVisibleInTheCondition) {
  const StabilityResult r = runStabilityCase(named("h -> infinity"));
  EXPECT_GT(r.centreCondition, 10.0);
  EXPECT_LE(r.worstRelCompensated, r.worstRelNaive + 4 * std::numeric_limits<double>::epsilon());
}

}  // namespace
}  // namespace sphx
