// The Plummer model of eq. (12) and the exact field ∇P/ρ = Kγρ^(γ−2)∇ρ.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sphx/eos.hpp"
#include "sphx/plummer.hpp"
#include "support/quadrature.hpp"

namespace sphx {
namespace {

using test::GaussLegendre5;

TEST(Plummer, CentralDensityFollowsFromTheTotalMass) {
  const PlummerModel m(0.5, 2.0);
  EXPECT_DOUBLE_EQ(m.rho0(), 3.0 * 2.0 / (4.0 * std::numbers::pi * 0.125));
  EXPECT_DOUBLE_EQ(m.density(0.0), m.rho0());
  EXPECT_NEAR(m.density(0.5), m.rho0() * std::pow(2.0, -2.5), 1e-15 * m.rho0());
}

TEST(Plummer, EnclosedMassIsTheIntegralOfTheDensity) {
  for (const double rc : {0.01, 0.25, 1.0, 10.0}) {
    const PlummerModel m(rc, 1.0);
    for (const double r : {0.1 * rc, rc, 3.0 * rc, 30.0 * rc}) {
      const double integral = GaussLegendre5::composite(
          [&m](double s) { return 4.0 * std::numbers::pi * s * s * m.density(s); }, 0.0, r, 400);
      EXPECT_NEAR(m.enclosedMass(r), integral, 1e-12) << "rc = " << rc << ", r = " << r;
    }
    EXPECT_DOUBLE_EQ(m.enclosedMass(PlummerModel::kNoTruncation), 1.0);
    EXPECT_NEAR(m.enclosedMass(1e6 * rc), 1.0, 1e-11);
  }
}

TEST(Plummer, TruncatedSphereHoldsTheWholeMassInsideItsRadius) {
  const PlummerModel m(0.25, 1.0, 0.75);
  const double integral = GaussLegendre5::composite(
      [&m](double s) { return 4.0 * std::numbers::pi * s * s * m.density(s); }, 0.0, 0.75, 400);
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_NEAR(m.enclosedMass(0.75), 1.0, 1e-14);
  EXPECT_EQ(m.density(0.76), 0.0);
}

TEST(Plummer, RejectsNonPositiveParameters) {
  EXPECT_THROW(PlummerModel(0.0), std::invalid_argument);
  EXPECT_THROW(PlummerModel(-1.0), std::invalid_argument);
  EXPECT_THROW(PlummerModel(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(PlummerModel(1.0, 1.0, -2.0), std::invalid_argument);
  EXPECT_THROW(PlummerModel(std::nan("")), std::invalid_argument);
}

// ∇P/ρ from central differences of P(ρ(x)) = K ρ(x)^γ, divided by ρ(x).
TEST(ExactField, MatchesFiniteDifferencesOfThePressure) {
  const PlummerModel m(0.25, 1.0);
  for (const double gamma : {1.0001, 1.4, 5.0 / 3.0, 2.0, 3.0}) {
    const Polytrope eos{gamma, 1.7};
    for (const Vec3& x : {Vec3(0.01, 0.02, -0.03), Vec3(0.25, 0.0, 0.0), Vec3(-0.3, 0.2, 0.33),
                          Vec3(1.0, -2.0, 0.5)}) {
      const double eps = 1e-6 * m.rc();
      Vec3 fd;
      for (int d = 0; d < 3; ++d) {
        Vec3 s = Vec3::Zero();
        s[d] = eps;
        fd[d] = (eos.pressure(m.density((x + s).norm())) - eos.pressure(m.density((x - s).norm()))) / (2.0 * eps);
      }
      fd /= m.density(x.norm());
      const Vec3 e = exactPressureField(m, eos, x);
      EXPECT_LT((e - fd).norm(), 1e-7 * e.norm()) << "gamma " << gamma << " at " << x.transpose();
      EXPECT_NEAR(e.normalized().dot(-x.normalized()), 1.0, 1e-14) << "points to the centre";
    }
  }
}

TEST(ExactField, VanishesAtTheCentre) {
  const PlummerModel m(0.25);
  EXPECT_EQ(exactPressureField(m, Polytrope{5.0 / 3.0}, Vec3::Zero()), Vec3::Zero());
}

}  // namespace
}  // namespace sphx
