// The M4 cubic spline of eq. (2): normalisation, moments, values, maximum slope, derivative.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sphx/kernel.hpp"
#include "support/quadrature.hpp"

namespace sphx {
namespace {

using test::GaussLegendre5;
constexpr double kPi = std::numbers::pi;
const double kHs[] = {0.05, 1.0, 3.7};

TEST(Quadrature, FivePointRuleIsExactToDegreeNine) {
  for (int k = 0; k <= 9; ++k) {
    const double got = GaussLegendre5::integrate([k](double x) { return std::pow(x, k); }, 0.0, 2.0);
    EXPECT_NEAR(got, std::pow(2.0, k + 1) / (k + 1), 1e-13 * std::pow(2.0, k + 1)) << "degree " << k;
  }
}

// ∫ W dV = 4π ∫_0^{2h} W r² dr = 1. The integrand is a polynomial of degree 5 on [0,h] and [h,2h].
TEST(CubicSpline, IsNormalisedInThreeDimensions) {
  for (const double h : kHs) {
    const auto f = [h](double r) { return 4.0 * kPi * r * r * CubicSpline::evaluate(r, h).w; };
    const double integral = GaussLegendre5::integrate(f, 0.0, h) + GaussLegendre5::integrate(f, h, 2.0 * h);
    EXPECT_NEAR(integral, 1.0, 1e-14) << "h = " << h;
  }
}

// ∫ x_i ∂_j W dV = −δ_ij, as a true 3-D integral of the gradient vector: Gauss-Legendre in r (per
// piece) and cos θ, trapezoid in φ (exact for the degree-2 trigonometric integrand).
TEST(CubicSpline, FirstMomentOfGradientIsMinusIdentity) {
  for (const double h : kHs) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    constexpr int kPhi = 8;
    for (const auto& [a, b] : {std::pair{0.0, h}, std::pair{h, 2.0 * h}}) {
      for (std::size_t ir = 0; ir < 5; ++ir) {
        const double r = 0.5 * (a + b) + 0.5 * (b - a) * GaussLegendre5::kNodes[ir];
        const double wr = 0.5 * (b - a) * GaussLegendre5::kWeights[ir];
        for (std::size_t im = 0; im < 5; ++im) {
          const double mu = GaussLegendre5::kNodes[im];
          const double wm = GaussLegendre5::kWeights[im];
          for (int ip = 0; ip < kPhi; ++ip) {
            const double phi = 2.0 * kPi * (ip + 0.5) / kPhi;
            const double s = std::sqrt(1.0 - mu * mu);
            const Vec3 x = r * Vec3(s * std::cos(phi), s * std::sin(phi), mu);
            const Vec3 g = kernelGradient<CubicSpline>(x, h);
            m += (wr * wm * (2.0 * kPi / kPhi) * r * r) * (x * g.transpose());
          }
        }
      }
    }
    EXPECT_TRUE(m.isApprox(-Eigen::Matrix3d::Identity(), 1e-13)) << "h = " << h << "\n" << m;
    EXPECT_LT((m + Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(CubicSpline, ValuesAtCentreAndAtH) {
  for (const double h : kHs) {
    const double h3 = h * h * h;
    EXPECT_DOUBLE_EQ(CubicSpline::evaluate(0.0, h).w, 1.0 / (kPi * h3));
    EXPECT_DOUBLE_EQ(CubicSpline::evaluate(h, h).w, 1.0 / (4.0 * kPi * h3));
    EXPECT_LT(CubicSpline::evaluate(2.0 * h, h).w, 1e-40);  // 0, up to the rounding of 2h/h
    EXPECT_EQ(CubicSpline::evaluate(5.0 * h, h).dwdr, 0.0);
  }
}

// |∂W/∂r| = |f'(v)|/(π h⁴) with f'(v) = −3v + 9v²/4 on [0,1], whose extremum −1 is at v = 2/3.
TEST(CubicSpline, MaximumSlopeIsOneOverPiH4AtTwoThirdsH) {
  for (const double h : kHs) {
    const double expected = 1.0 / (kPi * std::pow(h, 4));
    EXPECT_NEAR(std::fabs(CubicSpline::evaluate(2.0 * h / 3.0, h).dwdr), expected, 1e-14 * expected);
    constexpr int kSteps = 60000;
    double best = 0.0;
    double argBest = 0.0;
    for (int k = 1; k < kSteps; ++k) {
      const double r = 2.0 * h * k / kSteps;
      const double s = std::fabs(CubicSpline::evaluate(r, h).dwdr);
      if (s > best) {
        best = s;
        argBest = r;
      }
    }
    EXPECT_LE(best, expected * (1.0 + 1e-14));
    EXPECT_NEAR(argBest, 2.0 * h / 3.0, 2.0 * h / kSteps);
  }
}

TEST(CubicSpline, GradientMatchesFiniteDifferences) {
  const double h = 0.7;
  const double scale = 1.0 / (kPi * std::pow(h, 4));  // max |∇W|
  const double eps = 1e-6;
  for (int k = 0; k < 200; ++k) {
    // Points spread over the whole support, including across v = 1 and near v = 2.
    const double r = 2.05 * h * (k + 0.5) / 200.0;
    const Vec3 dir = Vec3(std::cos(0.37 * k), std::sin(0.37 * k) * std::cos(1.1 * k), std::sin(1.1 * k))
                         .normalized();
    const Vec3 x = r * dir;
    Vec3 fd;
    for (int d = 0; d < 3; ++d) {
      Vec3 step = Vec3::Zero();
      step[d] = eps;
      fd[d] = (CubicSpline::evaluate((x + step).norm(), h).w - CubicSpline::evaluate((x - step).norm(), h).w) /
              (2.0 * eps);
    }
    EXPECT_LT((kernelGradient<CubicSpline>(x, h) - fd).norm(), 1e-7 * scale) << "r/h = " << r / h;
  }
}

TEST(CubicSpline, IsContinuousWithItsSlopeAcrossThePieces) {
  const double h = 1.3;
  for (const double v : {1.0, 2.0}) {
    const auto below = CubicSpline::evaluate(std::nextafter(v * h, 0.0), h);
    const auto above = CubicSpline::evaluate(std::nextafter(v * h, 10.0), h);
    EXPECT_NEAR(below.w, above.w, 1e-14);
    EXPECT_NEAR(below.dwdr, above.dwdr, 1e-14);
  }
}

TEST(CubicSpline, GradientIsZeroForCoincidentParticles) {
  const Vec3 g = kernelGradient<CubicSpline>(Vec3::Zero(), 0.1);
  EXPECT_EQ(g, Vec3::Zero());
  EXPECT_TRUE(g.allFinite());
}

}  // namespace
}  // namespace sphx
