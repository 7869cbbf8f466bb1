// The sampler of eq. (13): reproducible bits, the right radial law, isotropic directions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>

#include "sphx/random.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

// The reference outputs of SplitMix64 for seed 1234567 (Vigna's splitmix64.c, as quoted by the
// xoshiro authors and Java's SplittableRandom tests).
TEST(SplitMix64, MatchesTheReferenceSequence) {
  SplitMix64 rng(1234567);
  const std::uint64_t expected[] = {6457827717110365317ULL, 3203168211198807973ULL, 9817491932198370423ULL,
                                    4593380528125082431ULL, 16408922859458223821ULL};
  for (const std::uint64_t e : expected) EXPECT_EQ(rng.next(), e);
}

TEST(SplitMix64, UniformIsTheTop53BitsScaled) {
  SplitMix64 a(99);
  SplitMix64 b(99);
  for (int k = 0; k < 1000; ++k) {
    const double u = a.uniform();
    EXPECT_EQ(u, std::ldexp(static_cast<double>(b.next() >> 11U), -53));
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

std::uint64_t fnv1a(const Positions& p) {
  std::uint64_t hash = 1469598103934665603ULL;
  const auto* bytes = reinterpret_cast<const unsigned char*>(p.data());
  for (std::size_t i = 0; i < static_cast<std::size_t>(p.size()) * sizeof(double); ++i) {
    hash ^= bytes[i];
    hash *= 1099511628211ULL;
  }
  return hash;
}

// A pin, as the sampler's promise needs: these bits must never change, on any compiler or library.
// The value was recorded when the sampler was written; a change here breaks every saved study.
TEST(Sampler, BitsArePinnedByChecksum) {
  const Positions p = samplePlummer(PlummerModel(0.25), 1000, 2026);
  EXPECT_EQ(fnv1a(p), 0x52034f02c8e45112ULL) << std::hex << fnv1a(p);
}

TEST(Sampler, SameSeedSameParticlesOtherSeedOthers) {
  const PlummerModel m(0.5);
  const Positions a = samplePlummer(m, 500, 7);
  const Positions b = samplePlummer(m, 500, 7);
  const Positions c = samplePlummer(m, 500, 8);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())), 0);
  EXPECT_NE(fnv1a(a), fnv1a(c));
  // A prefix property: the first particles do not depend on N.
  const Positions d = samplePlummer(m, 100, 7);
  EXPECT_EQ(d, a.leftCols(100));
}

// One-sample Kolmogorov-Smirnov statistic D = sup |F_n − F|.
double ksStatistic(std::vector<double> xs, const std::function<double(double)>& cdf) {
  std::sort(xs.begin(), xs.end());
  const double n = static_cast<double>(xs.size());
  double d = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double f = cdf(xs[i]);
    d = std::max({d, f - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - f});
  }
  return d;
}

// The critical value at significance α = 0.001: c(α)/√n with c = √(−ln(α/2)/2) ≈ 1.949.
double ksThreshold(std::size_t n) { return std::sqrt(-0.5 * std::log(0.0005)) / std::sqrt(static_cast<double>(n)); }

constexpr std::size_t kN = 20000;

TEST(Sampler, RadiiFollowTheEnclosedMass) {
  for (const double rc : {0.25, 1.0}) {
    const PlummerModel m(rc);
    const Positions p = samplePlummer(m, kN, 11);
    std::vector<double> r(kN);
    for (std::size_t i = 0; i < kN; ++i) r[i] = p.col(static_cast<Eigen::Index>(i)).norm();
    const double d = ksStatistic(r, [&m](double x) { return m.enclosedMass(x) / m.mass(); });
    EXPECT_LT(d, ksThreshold(kN)) << "rc = " << rc;
    // The test has power: the same radii are rejected against a sphere 5 % larger.
    const PlummerModel wrong(1.05 * rc);
    EXPECT_GT(ksStatistic(r, [&wrong](double x) { return wrong.enclosedMass(x); }), ksThreshold(kN));
  }
}

TEST(Sampler, TruncatedRadiiFollowTheTruncatedMass) {
  const PlummerModel m(0.25, 1.0, 0.6);
  const Positions p = samplePlummer(m, kN, 12);
  std::vector<double> r(kN);
  for (std::size_t i = 0; i < kN; ++i) r[i] = p.col(static_cast<Eigen::Index>(i)).norm();
  EXPECT_LT(*std::max_element(r.begin(), r.end()), 0.6);
  EXPECT_LT(ksStatistic(r, [&m](double x) { return m.enclosedMass(x) / m.mass(); }), ksThreshold(kN));
}

TEST(Sampler, DirectionsAreIsotropic) {
  const Positions p = samplePlummer(PlummerModel(0.25), kN, 13);
  std::vector<double> mu(kN);
  std::vector<double> phi(kN);
  Vec3 mean = Vec3::Zero();
  for (std::size_t i = 0; i < kN; ++i) {
    const Vec3 n = p.col(static_cast<Eigen::Index>(i)).normalized();
    mu[i] = n.z();
    phi[i] = std::atan2(n.y(), n.x()) + std::numbers::pi;
    mean += n / static_cast<double>(kN);
  }
  EXPECT_LT(ksStatistic(mu, [](double x) { return 0.5 * (x + 1.0); }), ksThreshold(kN));
  EXPECT_LT(ksStatistic(phi, [](double x) { return x / (2.0 * std::numbers::pi); }), ksThreshold(kN));
  // Each component of the mean unit vector has variance 1/(3N), so 3N|mean|² ~ χ²(3);
  // P(χ²(3) > 16.27) = 0.001.
  EXPECT_LT(3.0 * kN * mean.squaredNorm(), 16.27);
}

TEST(Sampler, RejectsZeroParticles) {
  EXPECT_THROW(samplePlummer(PlummerModel(0.25), 0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace sphx
