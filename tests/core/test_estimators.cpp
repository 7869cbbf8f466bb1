// The tree-based estimators against the brute-force oracle, for uniform and per-particle h.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "oracle/brute_force.hpp"
#include "sphx/estimators.hpp"
#include "sphx/field_engine.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

constexpr double kRc = 0.25;

ParticleSet plummerSet(std::size_t n, std::uint64_t seed) {
  return ParticleSet::equalMass(samplePlummer(PlummerModel(kRc), n, seed), 1.0);
}

// ρ, N_n and the field, column by column; the field's tolerance is relative to Σ|terms|, the size of
// what cancels in the sum (the tree visits neighbours in another order than the oracle).
void expectMatchesOracle(const ParticleSet& ps, const FieldEstimate& f, const std::vector<double>& h,
                         double gamma, KernelKind kernel = KernelKind::M4) {
  const oracle::Field o = oracle::pressureField(ps.positions(), ps.masses(), h, gamma, kernel);
  const std::vector<double> rho = oracle::density(ps.positions(), ps.masses(), h, kernel);
  for (std::size_t k = 0; k < f.ids.size(); ++k) {
    const ParticleId i = f.ids[k];
    EXPECT_NEAR(f.h[k], h[i], 1e-15 * h[i]);
    EXPECT_NEAR(f.rho[k], rho[i], 1e-12 * rho[i]) << "particle " << i;
    EXPECT_EQ(f.neighbours[k], o.neighbours[i]) << "particle " << i;
    const double err = (f.field.col(static_cast<Eigen::Index>(k)) - o.value.col(i)).norm();
    EXPECT_LE(err, 1e-12 * o.scale[i]) << "particle " << i << " |field| " << o.value.col(i).norm();
  }
}

TEST(Estimators, UniformHMatchesOracle) {
  const ParticleSet ps = plummerSet(600, 21);
  for (const double h : {0.02, 0.08, 0.4, 3.0}) {
    for (const double gamma : {1.4, 5.0 / 3.0, 2.0}) {
      const FieldEstimate f = sphPressureField(ps, Polytrope{gamma}, UniformH{h}, allParticles(ps.size()));
      expectMatchesOracle(ps, f, std::vector<double>(ps.size(), h), gamma);
    }
  }
}

TEST(Estimators, FixedNeighbourCountMatchesOracle) {
  const ParticleSet ps = plummerSet(600, 22);
  for (const std::size_t count : {1UL, 8UL, 60UL, 400UL}) {
    const std::vector<double> h = oracle::fixedNeighbourH(ps.positions(), count);
    // With one neighbour the field is that neighbour's term alone, at v just below 2, where (2 − v)²
    // turns an ulp of v into ~10⁻¹² of the term on the ISAs without AVX-512 (their v comes from other
    // roundings than the oracle's √): the field is held to the oracle from 3 neighbours on.
    if (count < 3) continue;
    const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{count}, allParticles(ps.size()));
    expectMatchesOracle(ps, f, h, 5.0 / 3.0);
    for (const std::uint32_t nn : f.neighbours) EXPECT_EQ(nn, count);
  }
}

// The neighbour search guesses each particle's cut from the particle before it and falls back when
// the guess is short, and its pair lists stand on what it scanned. Clumps whose scales differ by 10⁵,
// a sparse halo of lone particles around them and a lattice (equal distances everywhere) make the
// guesses wrong in both directions: h must still be the oracle's bit for bit, and every particle must
// see exactly its neighbours in the field (the lists stand on the search).
TEST(Estimators, NeighbourSearchIsExactOnClumpsHaloAndLattice) {
  const Positions plummer = samplePlummer(PlummerModel(kRc), 900, 41);
  Positions x(3, 1400);
  for (Eigen::Index i = 0; i < 900; ++i) {
    const double scale = i < 300 ? 1e-3 : (i < 600 ? 1.0 : 100.0);
    x.col(i) = plummer.col(i) * scale + Vec3(static_cast<double>(i / 300) * 7.0, 0.0, 0.0);
  }
  for (Eigen::Index i = 900; i < 1000; ++i)  // lone particles far out, one per direction
    x.col(i) = Vec3(std::sin(0.37 * static_cast<double>(i)), std::cos(1.3 * static_cast<double>(i)),
                    std::sin(2.1 * static_cast<double>(i))) * (50.0 + 3.0 * static_cast<double>(i - 900));
  for (Eigen::Index i = 1000; i < 1400; ++i) {  // a cubic lattice, 8 × 10 × 5, spacing 0.5
    const Eigen::Index l = i - 1000;
    x.col(i) = Vec3(500.0 + 0.5 * static_cast<double>(l % 8), 0.5 * static_cast<double>((l / 8) % 10),
                    0.5 * static_cast<double>(l / 80));
  }
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  const BucketTree tree(x, Eigen::VectorXd::Ones(x.cols()));
  for (const std::size_t count : {1UL, 3UL, 17UL, 64UL, 129UL}) {
    const std::vector<double> expected = oracle::fixedNeighbourH(x, count);
    EXPECT_EQ(fixedNeighbourH(tree, count), expected) << count << " neighbours";
    // With one neighbour the field is that neighbour's term alone, at v just below 2, where (2 − v)²
    // turns an ulp of v into ~10⁻¹² of the term on the ISAs without AVX-512 (their v comes from other
    // roundings than the oracle's √): the field is held to the oracle from 3 neighbours on.
    if (count < 3) continue;
    const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{count}, allParticles(ps.size()));
    const oracle::Field o = oracle::pressureField(x, ps.masses(), expected, 5.0 / 3.0);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      ASSERT_EQ(f.neighbours[i], o.neighbours[i]) << "particle " << i << ", " << count << " neighbours";
      ASSERT_LE((f.field.col(static_cast<Eigen::Index>(i)) - o.value.col(static_cast<Eigen::Index>(i))).norm(),
                1e-12 * o.scale[i])
          << "particle " << i << ", " << count << " neighbours";
    }
  }
}

TEST(Estimators, DensityMatchesOracle) {
  const ParticleSet ps = plummerSet(500, 23);
  const std::vector<double> h = oracle::fixedNeighbourH(ps.positions(), 32);
  const std::vector<double> rho = sphDensity(ps, allParticles(ps.size()), h);
  const std::vector<double> expected = oracle::density(ps.positions(), ps.masses(), h);
  for (std::size_t i = 0; i < rho.size(); ++i) EXPECT_NEAR(rho[i], expected[i], 1e-13 * expected[i]);
}

// A probe subset computes densities only around the probes (kd-tree path); every particle as a probe
// runs the whole-field engine. Both agree to rounding: 1e-12 of the terms' size from the oracle.
TEST(Estimators, ProbeSubsetAgreesWithTheWholeFieldEngine) {
  const ParticleSet ps = plummerSet(2000, 24);
  const IdList probes = {5, 1999, 0, 777, 5};
  for (const SmoothingRule& rule : {SmoothingRule{UniformH{0.05}}, SmoothingRule{FixedNeighbours{40}}}) {
    const FieldEstimate all = sphPressureField(ps, Polytrope{1.4}, rule, allParticles(ps.size()));
    const FieldEstimate sub = sphPressureField(ps, Polytrope{1.4}, rule, probes);
    const oracle::Field o = oracle::pressureField(ps.positions(), ps.masses(), all.h, 1.4);
    ASSERT_EQ(sub.ids, probes);
    for (std::size_t k = 0; k < probes.size(); ++k) {
      EXPECT_LE((sub.field.col(static_cast<Eigen::Index>(k)) - all.field.col(probes[k])).norm(), 1e-12 * o.scale[probes[k]]);
      EXPECT_NEAR(sub.rho[k], all.rho[probes[k]], 1e-13 * all.rho[probes[k]]);
      EXPECT_EQ(sub.neighbours[k], all.neighbours[probes[k]]);
      EXPECT_EQ(sub.h[k], all.h[probes[k]]);
    }
  }
}

TEST(Estimators, OneAndTwoThreadsGiveIdenticalBits) {
  const ParticleSet ps = plummerSet(3000, 25);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const FieldEstimate one = sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{50}, allParticles(ps.size()));
  omp_set_num_threads(2);
  const FieldEstimate two = sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{50}, allParticles(ps.size()));
  omp_set_num_threads(saved);
  EXPECT_EQ(one.field, two.field);  // each sum runs on one thread in tree order: tolerance 0
  EXPECT_EQ(one.rho, two.rho);
}

// With one h the engine visits each pair once (the symmetric form) and adds j's share into the
// accumulators of one of a fixed number of parts of the work (set by N alone), summed in a fixed order: the thread count does
// not change a bit. 1, 2 and 3 threads (3 takes the parts in another grouping) give identical results.
TEST(Estimators, UniformHThreadsGiveIdenticalBits) {
  const ParticleSet ps = plummerSet(3000, 29);
  const int saved = omp_get_max_threads();
  std::vector<FieldEstimate> runs;
  for (const int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    runs.push_back(sphPressureField(ps, Polytrope{5.0 / 3.0}, UniformH{0.08}, allParticles(ps.size())));
  }
  omp_set_num_threads(saved);
  for (std::size_t k = 1; k < runs.size(); ++k) {
    EXPECT_EQ(runs[0].field, runs[k].field);
    EXPECT_EQ(runs[0].rho, runs[k].rho);
    EXPECT_EQ(runs[0].neighbours, runs[k].neighbours);
  }
}

// The η rule, h_i = η (m_i/ρ_i)^{1/3}, against a brute force that shares no code with the engine:
// bisection on every particle at once (Σ_j m_j W(r_ij, h) h³ never decreases in h) over the O(N²)
// oracle density, 200 halvings; then ρ and the field at those h against the oracle. Both the
// whole-field engine and the probe path (k-d tree) are held to it, at unequal masses too.
std::vector<double> bruteEtaH(const ParticleSet& ps, double eta, KernelKind kernel = KernelKind::M4) {
  const std::size_t n = ps.size();
  std::vector<double> lo(n, 0.0), hi(n, 100.0);
  for (int it = 0; it < 200; ++it) {
    std::vector<double> mid(n);
    for (std::size_t i = 0; i < n; ++i) mid[i] = 0.5 * (lo[i] + hi[i]);
    const std::vector<double> rho = oracle::density(ps.positions(), ps.masses(), mid, kernel);
    for (std::size_t i = 0; i < n; ++i) {
      const double m = ps.masses()[static_cast<Eigen::Index>(i)];
      (rho[i] * mid[i] * mid[i] * mid[i] < m * eta * eta * eta ? lo[i] : hi[i]) = mid[i];
    }
  }
  for (std::size_t i = 0; i < n; ++i) lo[i] = 0.5 * (lo[i] + hi[i]);
  return lo;
}

// A sample where Newton's first steps take some particles' 2h past their cluster's list, so they finish
// over a wider walk (the path that once summed 0 · NaN from the padding lanes).
TEST(Estimators, EtaRuleRootsThatOutgrowTheirListAreStillRoots) {
  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(kRc), 500, 4), 1.0);
  const std::vector<double> h = bruteEtaH(ps, 1.3);
  const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{1.3}, allParticles(ps.size()));
  for (std::size_t i = 0; i < ps.size(); ++i) ASSERT_NEAR(f.h[i], h[i], 1e-12 * h[i]) << "particle " << i;
}

// Where the mass coincident with a particle (itself included) exceeds π m η³, no h satisfies the rule:
// a clear refusal on both paths, not an h of 2⁻⁴⁰⁰ and a NaN field (found by review).
TEST(Estimators, EtaRuleRefusesParticlesThatCoincideTooMuch) {
  Positions x = samplePlummer(PlummerModel(kRc), 40, 33);
  for (Eigen::Index i = 1; i < 7; ++i) x.col(i) = x.col(0);  // 7 coincide; π·1.2³ = 5.43 < 7
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{1.2}, allParticles(ps.size())), std::invalid_argument);
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{1.2}, {3}), std::invalid_argument);
  // 5 coinciding do not: the rule has a root for every particle.
  Positions y = samplePlummer(PlummerModel(kRc), 40, 33);
  for (Eigen::Index i = 1; i < 5; ++i) y.col(i) = y.col(0);
  const ParticleSet ok = ParticleSet::equalMass(y, 1.0);
  const FieldEstimate f = sphPressureField(ok, Polytrope{5.0 / 3.0}, EtaRule{1.2}, allParticles(ok.size()));
  EXPECT_TRUE(f.field.allFinite());
}

// A particle so far out that its d² to every other overflows: its (count+1)-th distance is infinite, so
// is its h (as the oracle's), and the search ends (it once grew its reach forever; found by review).
TEST(Estimators, NeighbourSearchEndsWhenDistancesOverflow) {
  Positions x = Positions::Zero(3, 5);
  for (Eigen::Index i = 0; i < 4; ++i) x(0, i) = static_cast<double>(i);
  x(0, 4) = 1e155;
  const std::vector<double> expected = oracle::fixedNeighbourH(x, 1);
  const std::vector<double> h = fixedNeighbourH(BucketTree(x, Eigen::VectorXd::Ones(5)), 1);
  EXPECT_EQ(h, expected);
  EXPECT_TRUE(std::isinf(h[4]));
}

// The clusters' padding lanes sit at 10³⁰⁰; a particle there would be found at d² = 0 from them (a
// reviewer's case: h for one neighbour was refused as "coincident"). Such coordinates are refused.
TEST(Estimators, CoordinatesAtThePaddingAreRefused) {
  Positions x = Positions::Zero(3, 9);
  for (Eigen::Index i = 0; i < 9; ++i) x(0, i) = static_cast<double>(i);
  x.col(0) = Vec3(1e300, 1e300, 1e300);
  EXPECT_THROW(BucketTree(x, Eigen::VectorXd::Ones(9)), std::invalid_argument);
  x.col(0) = Vec3(1e298, 0.0, 0.0);  // far, but below the padding's reach: h is the oracle's
  EXPECT_EQ(fixedNeighbourH(BucketTree(x, Eigen::VectorXd::Ones(9)), 1), oracle::fixedNeighbourH(x, 1));
}

TEST(Estimators, EtaRuleMatchesABruteForceRootAndTheOracle) {
  Positions x = samplePlummer(PlummerModel(kRc), 400, 31);
  Eigen::VectorXd m(x.cols());
  for (Eigen::Index i = 0; i < m.size(); ++i) m[i] = (1.0 + 0.5 * std::sin(0.7 * static_cast<double>(i))) / 400.0;
  for (const ParticleSet& ps : {ParticleSet::equalMass(x, 1.0), ParticleSet(x, m)}) {
    for (const double eta : {0.9, 1.2, 2.0}) {
      const std::vector<double> h = bruteEtaH(ps, eta);
      const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{eta}, allParticles(ps.size()));
      const IdList probes = {0, 17, 399, 200};
      const FieldEstimate sub = sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{eta}, probes);
      for (std::size_t i = 0; i < ps.size(); ++i) {
        ASSERT_NEAR(f.h[i], h[i], 1e-12 * h[i]) << "particle " << i << " eta " << eta;
        // ρ = m η³/h³ at the root, to the root's precision
        const double mi = ps.masses()[static_cast<Eigen::Index>(i)];
        EXPECT_NEAR(f.rho[i] * f.h[i] * f.h[i] * f.h[i], mi * eta * eta * eta, 1e-12 * mi * eta * eta * eta);
      }
      for (std::size_t k = 0; k < probes.size(); ++k) EXPECT_NEAR(sub.h[k], h[probes[k]], 1e-12 * h[probes[k]]);
      expectMatchesOracle(ps, f, f.h, 5.0 / 3.0);
    }
  }
  // No root: η at or below π^(−1/3), where W(0) m alone exceeds m η³/h³ at every h.
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{0.68}, allParticles(ps.size())), std::invalid_argument);
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{0.68}, {3}), std::invalid_argument);
}

TEST(Estimators, CoincidentParticlesAreValidInput) {
  Positions x = samplePlummer(PlummerModel(kRc), 300, 26);
  x.col(1) = x.col(0);
  x.col(2) = x.col(0);
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, UniformH{0.1}, allParticles(ps.size()));
  EXPECT_TRUE(f.field.allFinite());
  expectMatchesOracle(ps, f, std::vector<double>(ps.size(), 0.1), 5.0 / 3.0);
  // Three particles in one place: h for 1 neighbour would be 0, which is refused.
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{1}, {0}), std::invalid_argument);
}

// Modulus from h_mod, direction from k·h_mod: each part against the oracle at its own h.
TEST(Estimators, DoubleKernelFieldTakesModulusAndDirectionFromTheirKernels) {
  const ParticleSet ps = plummerSet(700, 30);
  for (const double ratio : {2.0, std::cbrt(2.0)}) {
    const FieldEstimate d = doubleKernelField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{40}, ratio);
    const std::vector<double> hMod = oracle::fixedNeighbourH(ps.positions(), 40);
    std::vector<double> hDir(hMod);
    for (double& h : hDir) h *= ratio;
    const oracle::Field mod = oracle::pressureField(ps.positions(), ps.masses(), hMod, 5.0 / 3.0);
    const oracle::Field dir = oracle::pressureField(ps.positions(), ps.masses(), hDir, 5.0 / 3.0);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Vec3 got = d.field.col(static_cast<Eigen::Index>(i));
      EXPECT_NEAR(got.norm(), mod.value.col(i).norm(), 1e-12 * mod.scale[i]);
      EXPECT_NEAR(got.normalized().dot(dir.value.col(i).normalized()), 1.0, 1e-10 * dir.scale[i] / dir.value.col(i).norm());
      EXPECT_EQ(d.neighbours[i], 40U);
    }
  }
  EXPECT_THROW(doubleKernelField(ps, Polytrope{1.4}, UniformH{0.1}, 0.0), std::invalid_argument);
}

TEST(Estimators, MonteCarloMatchesOracle) {
  const ParticleSet ps = plummerSet(800, 27);
  const PlummerModel model(kRc);
  Positions at(3, 4);
  at << 0.0, 0.1, -0.3, 0.02, 0.0, 0.05, 0.2, 0.0, 0.0, 0.0, 0.1, -0.6;
  for (const double gamma : {1.4, 2.0}) {
    const Positions mc = monteCarloField(ps, model, Polytrope{gamma}, 0.15, at);
    const Positions expected = oracle::monteCarlo(ps.positions(), ps.masses(), 0.15, gamma, kRc, 1.0, at);
    for (Eigen::Index k = 0; k < at.cols(); ++k)
      EXPECT_LE((mc.col(k) - expected.col(k)).norm(), 1e-12 * (1.0 + expected.col(k).norm()));
  }
}

TEST(Estimators, RejectBadInput) {
  const ParticleSet ps = plummerSet(100, 28);
  EXPECT_THROW(sphPressureField(ps, Polytrope{1.4}, UniformH{0.1}, {100}), std::invalid_argument);
  EXPECT_THROW(sphPressureField(ps, Polytrope{1.4}, UniformH{0.0}, {0}), std::invalid_argument);
  EXPECT_THROW(sphPressureField(ps, Polytrope{1.4}, FixedNeighbours{0}, {0}), std::invalid_argument);
  EXPECT_THROW(sphPressureField(ps, Polytrope{1.4}, FixedNeighbours{99}, {0}), std::invalid_argument);
  Positions bad = Positions::Zero(3, 2);
  bad(0, 1) = std::nan("");
  EXPECT_THROW(ParticleSet::equalMass(bad), std::invalid_argument);
  EXPECT_THROW(ParticleSet::equalMass(Positions(3, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace sphx

namespace sphx {
namespace {

// Every kernel (issue 14) on every path against the O(N²) oracle, which writes each kernel again from
// its definition: the engine's symmetric form (uniform h), its gather form (the fixed count, whose h puts
// the count within the kernel's own support ζh), the η rule (the brute-force bisection over the oracle's
// density), and the k-d tree path (a subset of probes). Unequal masses, so no mass folds away.
class EveryKernel : public ::testing::TestWithParam<KernelKind> {};

TEST_P(EveryKernel, EstimatorsMatchTheOracleOnEveryPath) {
  const KernelKind kernel = GetParam();
  Positions x = samplePlummer(PlummerModel(kRc), 500, 41);
  Eigen::VectorXd m(x.cols());
  for (Eigen::Index i = 0; i < m.size(); ++i) m[i] = (1.0 + 0.4 * std::cos(1.3 * static_cast<double>(i))) / 500.0;
  const ParticleSet ps(x, m);
  const IdList all = allParticles(ps.size()), some = {0, 7, 123, 499, 250};
  const double gamma = 5.0 / 3.0;
  for (const double h : {0.03, 0.12, 0.6}) {
    SCOPED_TRACE("uniform h = " + std::to_string(h) + ", kernel " + kernelName(kernel));
    const std::vector<double> hs(ps.size(), h);
    expectMatchesOracle(ps, sphPressureField(ps, Polytrope{gamma}, UniformH{h}, all, kernel), hs, gamma, kernel);
    expectMatchesOracle(ps, sphPressureField(ps, Polytrope{gamma}, UniformH{h}, some, kernel), hs, gamma, kernel);
  }
  for (const std::size_t count : {10UL, 64UL}) {
    SCOPED_TRACE("count " + std::to_string(count) + ", kernel " + kernelName(kernel));
    const std::vector<double> h = oracle::fixedNeighbourH(ps.positions(), count, kernel);
    const FieldEstimate f = sphPressureField(ps, Polytrope{gamma}, FixedNeighbours{count}, all, kernel);
    expectMatchesOracle(ps, f, h, gamma, kernel);
    for (const std::uint32_t nn : f.neighbours) EXPECT_EQ(nn, count);
    expectMatchesOracle(ps, sphPressureField(ps, Polytrope{gamma}, FixedNeighbours{count}, some, kernel), h, gamma,
                        kernel);
  }
  {
    SCOPED_TRACE("eta rule, kernel " + kernelName(kernel));
    const double eta = 1.2;
    const std::vector<double> h = bruteEtaH(ps, eta, kernel);
    const FieldEstimate f = sphPressureField(ps, Polytrope{gamma}, EtaRule{eta}, all, kernel);
    for (std::size_t i = 0; i < ps.size(); ++i) ASSERT_NEAR(f.h[i], h[i], 1e-12 * h[i]) << "particle " << i;
    expectMatchesOracle(ps, f, f.h, gamma, kernel);
    const FieldEstimate sub = sphPressureField(ps, Polytrope{gamma}, EtaRule{eta}, some, kernel);
    for (std::size_t k = 0; k < some.size(); ++k) EXPECT_NEAR(sub.h[k], h[some[k]], 1e-12 * h[some[k]]);
  }
}

INSTANTIATE_TEST_SUITE_P(Estimators, EveryKernel, ::testing::ValuesIn(kKernelKinds),
                         [](const ::testing::TestParamInfo<KernelKind>& i) {
                           std::string n = kernelName(i.param);
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

// The η rule's lower limit follows the kernel: (σ f(0))^(1/3) (0.683 for M4, 0.611 for M5).
TEST(Estimators, EtaRuleLimitDependsOnTheKernel) {
  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(kRc), 100, 3), 1.0);
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{0.65}, allParticles(100), KernelKind::M4),
               std::invalid_argument);
  EXPECT_NO_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{0.65}, allParticles(100), KernelKind::M5));
  EXPECT_THROW(sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{0.6}, allParticles(100), KernelKind::M5),
               std::invalid_argument);
}

}  // namespace
}  // namespace sphx
