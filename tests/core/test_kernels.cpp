// The six kernels of issue 14 (kernel.hpp): normalisation by quadrature, the derivative against finite
// differences, continuity of W and ∂W/∂r at every piece boundary and at the support, the vector loops'
// form f'(v)/v against f', and the run-time names.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sphx/kernel.hpp"
#include "support/quadrature.hpp"

namespace sphx {
namespace {

using test::GaussLegendre5;
constexpr double kPi = std::numbers::pi;
const double kHs[] = {0.05, 1.0, 3.7};

template <class K>
class Kernels : public ::testing::Test {};
using AllKernels = ::testing::Types<CubicSpline, QuarticSpline, QuinticSpline, WendlandC2Kernel, WendlandC4Kernel, WendlandC6Kernel>;
TYPED_TEST_SUITE(Kernels, AllKernels);

// The pieces [0, b1), [b1, b2), …, [b_last, ζ) in units of h.
template <class K>
std::vector<double> pieceEdges() {
  std::vector<double> e{0.0};
  for (const double b : K::kBreaks) e.push_back(b);
  e.push_back(K::kSupport);
  return e;
}

// ∫ W dV = 4π ∫ W r² dr = 1, each piece (a polynomial of degree ≤ 13 with r²) by 5-point Gauss-Legendre
// on 64 sub-intervals, far beyond the 1e-14 asked. σ is not taken from the header's own formula: the
// integral checks the constant and the shape together.
TYPED_TEST(Kernels, IsNormalisedInThreeDimensions) {
  using K = TypeParam;
  const std::vector<double> edges = pieceEdges<K>();
  for (const double h : kHs) {
    const auto f = [h](double r) { return 4.0 * kPi * r * r * K::evaluate(r, h).w; };
    double integral = 0.0;
    for (std::size_t p = 0; p + 1 < edges.size(); ++p)
      integral += GaussLegendre5::composite(f, edges[p] * h, edges[p + 1] * h, 64);
    EXPECT_NEAR(integral, 1.0, 1e-14) << "h = " << h;
  }
}

// ∂W/∂r against a central difference of W in long double (step 1e-4 h, error O(step²) ≈ 1e-8 of the
// slope's scale), away from the piece boundaries.
TYPED_TEST(Kernels, DerivativeMatchesFiniteDifferences) {
  using K = TypeParam;
  for (const double h : kHs) {
    const long double step = 1e-4L * h;
    const double scale = K::kNorm / std::pow(h, 4);  // σ/h⁴: the slope's natural size
    double worst = 0.0;
    for (int k = 1; k < 400; ++k) {
      const double r = K::kSupport * h * k / 400.0;
      bool nearBreak = std::abs(r - K::kSupport * h) < 2e-4 * h;
      for (const double b : K::kBreaks) nearBreak = nearBreak || std::abs(r - b * h) < 2e-4 * h;
      if (nearBreak) continue;
      const long double lr = r, lh = h;
      const long double fd = (K::template evaluateAs<long double>(lr + step, lh)[0] -
                              K::template evaluateAs<long double>(lr - step, lh)[0]) / (2 * step);
      worst = std::max(worst, std::abs(static_cast<double>(fd) - K::evaluate(r, h).dwdr) / scale);
    }
    EXPECT_LT(worst, 1e-6) << "h = " << h;
  }
}

// W and ∂W/∂r are continuous at every piece boundary and vanish at the support (every kernel here is at
// least C¹), compared just below and just above each boundary in long double.
TYPED_TEST(Kernels, ValueAndSlopeAreContinuousAtThePieces) {
  using K = TypeParam;
  const long double eps = 1e-12L;
  std::vector<double> edges(K::kBreaks.begin(), K::kBreaks.end());
  edges.push_back(K::kSupport);
  for (const double b : edges) {
    const auto below = K::template evaluateAs<long double>(b - eps, 1.0L);
    const auto above = K::template evaluateAs<long double>(b + eps, 1.0L);
    EXPECT_LT(std::abs(static_cast<double>(below[0] - above[0])), 1e-9 * K::kNorm) << "v = " << b;
    EXPECT_LT(std::abs(static_cast<double>(below[1] - above[1])), 1e-9 * K::kNorm) << "v = " << b;
  }
  EXPECT_EQ(K::evaluate(K::kSupport, 1.0).w, 0.0);
  EXPECT_EQ(K::evaluate(K::kSupport * 1.5, 1.0).dwdr, 0.0);
  EXPECT_GT(K::evaluate(0.0, 1.0).w, 0.0);
  EXPECT_EQ(K::evaluate(0.0, 1.0).dwdr, 0.0);  // a smooth peak
}

// The vector loops use f'(v)/v; times v it is f'(v) to rounding, and W never rises with r.
TYPED_TEST(Kernels, SlopeOverVIsTheSlopeDividedByV) {
  using K = TypeParam;
  for (int k = 1; k < 1000; ++k) {
    const double v = K::kSupport * k / 1000.0;
    const double fp = K::template fPrime<double>(v);
    // The cubic spline's loops write f'/v themselves (cluster_kernels_body.inc), so only the others have it.
    if constexpr (requires { K::template gOverV<double>(v); }) {
      EXPECT_NEAR(v * K::template gOverV<double>(v), fp, 1e-13 * std::max(1.0, std::abs(fp))) << "v = " << v;
    }
    EXPECT_LE(fp, 0.0) << "v = " << v;
  }
}

TYPED_TEST(Kernels, FirstMomentOfGradientIsMinusIdentity) {
  using K = TypeParam;
  const std::vector<double> edges = pieceEdges<K>();
  const double h = 0.7;
  // ∫ x_i ∂_j W dV = −δ_ij; by symmetry it is −(4π/3)∫ r³ |∂W/∂r| dr ... computed as the radial integral
  // (4π/3) ∫ r³ ∂W/∂r dr, which integration by parts gives as −∫ W dV = −1.
  double s = 0.0;
  for (std::size_t p = 0; p + 1 < edges.size(); ++p)
    s += GaussLegendre5::composite([&](double r) { return 4.0 * kPi / 3.0 * r * r * r * K::evaluate(r, h).dwdr; },
                                   edges[p] * h, edges[p + 1] * h, 64);
  EXPECT_NEAR(s, -1.0, 1e-13);
}

// The pieces' polynomials (the sweep's moments) equal the kernel's f on every piece, and cover [0, ζ).
TEST(KernelPieces, PolynomialsEqualTheShapeOnEveryPiece) {
  for (const KernelKind k : kKernelKinds) {
    const std::vector<KernelPiece> pieces = kernelPieces(k), centred = kernelPieces(k, true);
    const KernelConstants kc = kernelConstants(k);
    ASSERT_FALSE(pieces.empty());
    EXPECT_EQ(pieces.front().lo, 0.0);
    EXPECT_EQ(pieces.back().hi, kc.support) << kernelName(k);
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (i > 0) {
        EXPECT_EQ(pieces[i].lo, pieces[i - 1].hi);
      }
      for (int s = 0; s <= 50; ++s) {
        const double v = pieces[i].lo + (pieces[i].hi - pieces[i].lo) * (s + 0.5) / 51.0;
        double f = 0.0;
        for (std::size_t q = pieces[i].c.size(); q-- > 0;) f = f * v + pieces[i].c[q];
        const double w = withKernel(k, [&]<class K>(K) { return K::evaluate(v, 1.0).w; }) / kc.norm;
        EXPECT_NEAR(f, w, 1e-12 * kc.f0) << kernelName(k) << " v = " << v;
        // The same about the piece's middle.
        const KernelPiece& c = centred[i];
        const double u = v - 0.5 * (c.lo + c.hi);
        double g = 0.0;
        for (std::size_t q = c.c.size(); q-- > 0;) g = g * u + c.c[q];
        EXPECT_NEAR(g, w, 1e-13 * kc.f0) << kernelName(k) << " about the middle, v = " << v;
      }
    }
  }
}

TEST(KernelNames, RoundTripAndUnknownNamesListTheKernels) {
  for (const KernelKind k : kKernelKinds) {
    EXPECT_EQ(parseKernel(kernelName(k)), k);
    const KernelConstants c = kernelConstants(k);
    EXPECT_NEAR(c.norm * c.invNorm, 1.0, 1e-15);
    EXPECT_GT(c.f0, 0.0);
  }
  EXPECT_EQ(kernelNames(), "m4, m5, m6, wendland-c2, wendland-c4, wendland-c6");
  try {
    parseKernel("gaussian");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'gaussian'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("wendland-c6"), std::string::npos);
  }
  EXPECT_EQ(kernelConstants(KernelKind::M5).support, 2.5);
  EXPECT_EQ(kernelConstants(KernelKind::M6).support, 3.0);
  EXPECT_EQ(kernelConstants(KernelKind::M4).f0, 1.0);
  EXPECT_EQ(kernelConstants(KernelKind::M5).f0, 115.0 / 8.0);
}

}  // namespace
}  // namespace sphx
