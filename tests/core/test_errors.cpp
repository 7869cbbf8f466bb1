// The error decomposition of eqs. (9)-(11) and its flags.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sphx/errors.hpp"
#include "sphx/random.hpp"

namespace sphx {
namespace {

TEST(Errors, KnownCases) {
  const Vec3 e(0.0, 0.0, -2.0);
  const ErrorTerms same = decomposeError(e, e);
  EXPECT_EQ(same.eR, 0.0);
  EXPECT_EQ(same.eMod, 0.0);
  EXPECT_EQ(same.eDir, 0.0);
  EXPECT_EQ(same.cosTheta, 1.0);
  EXPECT_EQ(same.flags, kErrorOk);

  const ErrorTerms opposite = decomposeError(e, -e);
  EXPECT_DOUBLE_EQ(opposite.eR, 2.0);
  EXPECT_DOUBLE_EQ(opposite.eDir, 2.0);
  EXPECT_DOUBLE_EQ(opposite.eMod, 0.0);
  EXPECT_DOUBLE_EQ(opposite.cosTheta, -1.0);

  const ErrorTerms doubled = decomposeError(e, 2.0 * e);
  EXPECT_DOUBLE_EQ(doubled.eR, 1.0);
  EXPECT_DOUBLE_EQ(doubled.eMod, 1.0);
  EXPECT_DOUBLE_EQ(doubled.eDir, 0.0);

  const ErrorTerms across = decomposeError(e, Vec3(2.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(across.eR, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(across.eDir, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(across.eMod, 0.0);
  EXPECT_DOUBLE_EQ(across.cosTheta, 0.0);
}

// eq. (10): E_r = |(n_e − n_a) + ((|e| − |a|)/|e|) n_a|, and the triangle inequality that follows.
TEST(Errors, IdentityOfEquationTenHolds) {
  SplitMix64 rng(5);
  const auto u = [&rng] { return 2.0 * rng.uniform() - 1.0; };
  for (int k = 0; k < 1000; ++k) {
    const Vec3 e(u(), u(), u());
    const Vec3 a = e + (0.1 + 2.0 * rng.uniform()) * Vec3(u(), u(), u());
    const ErrorTerms t = decomposeError(e, a);
    const Vec3 ne = e.normalized();
    const Vec3 na = a.normalized();
    const double eq10 = ((ne - na) + ((e.norm() - a.norm()) / e.norm()) * na).norm();
    EXPECT_NEAR(t.eR, eq10, 1e-14 * (1.0 + t.eR));
    EXPECT_LE(t.eR, t.eDir + t.eMod + 1e-14);
    EXPECT_NEAR(t.eDir * t.eDir, 2.0 - 2.0 * t.cosTheta, 1e-13);  // |n_e − n_a|² = 2 − 2 cos Θ
  }
}

TEST(Errors, UndefinedQuantitiesAreFlagged) {
  const ErrorTerms centre = decomposeError(Vec3::Zero(), Vec3(1.0, 0.0, 0.0));
  EXPECT_EQ(centre.flags, kExactZero);
  EXPECT_TRUE(std::isnan(centre.eR) && std::isnan(centre.eMod) && std::isnan(centre.eDir));

  const ErrorTerms none = decomposeError(Vec3(0.0, 0.0, -1.0), Vec3::Zero());
  EXPECT_EQ(none.flags, kZeroEstimate);
  EXPECT_DOUBLE_EQ(none.eR, 1.0);    // |e − 0|/|e|
  EXPECT_DOUBLE_EQ(none.eMod, 1.0);  // the modulus is entirely missed
  EXPECT_TRUE(std::isnan(none.eDir) && std::isnan(none.cosTheta));

  const double inf = std::numeric_limits<double>::infinity();
  const ErrorTerms bad = decomposeError(Vec3(inf, 0.0, 0.0), Vec3(1.0, 0.0, 0.0));
  EXPECT_EQ(bad.flags, kNonFinite);
  EXPECT_TRUE(std::isnan(bad.eR));
  EXPECT_EQ(decomposeError(Vec3(1.0, 0.0, 0.0), Vec3(std::nan(""), 0.0, 0.0)).flags, kNonFinite);

  EXPECT_EQ(errorFlagNames(kErrorOk), "ok");
  EXPECT_EQ(errorFlagNames(kExactZero | kZeroEstimate), "exact_zero|zero_estimate");
}

}  // namespace
}  // namespace sphx
