// The h sweep against the brute-force oracle and against direct evaluation, and the study's caching.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "oracle/brute_force.hpp"
#include "sphx/sampler.hpp"
#include "sphx/study.hpp"

namespace sphx {
namespace {

StudyParams smallStudy() {
  StudyParams p;
  p.n = 1500;
  p.rc = 0.25;
  p.seed = 41;
  p.probes = ShellProbes{4};
  p.hValues = 120;  // ~26 values per doubling of h, close to the default grid at N = 10⁴
  return p;
}

// Each probe's neighbourhood is every other particle ordered by d², ties by id, as a comparison sort of
// (d², id) pairs gives it; the sample has exact ties (copies of particles and mirror images).
TEST(Sweep, NeighbourhoodsAreSortedByDistanceThenId) {
  Positions x = samplePlummer(PlummerModel(0.25), 800, 17);
  for (Eigen::Index k = 0; k < 40; ++k) x.col(100 + k) = x.col(k);                 // coincident pairs
  for (Eigen::Index k = 0; k < 40; ++k) x.col(200 + k) = 2.0 * x.col(0) - x.col(300 + k);  // mirrored about 0
  const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
  const IdList probes = {0, 5, 100, 401};
  const SweepGeometry g = buildSweepGeometry(ps, probes, 40, KernelKind::M4);
  for (std::size_t p = 0; p < probes.size(); ++p) {
    std::vector<std::pair<double, ParticleId>> expected;
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      if (static_cast<ParticleId>(j) == probes[p]) continue;
      const Vec3 d = x.col(probes[p]) - x.col(j);
      expected.emplace_back(d.x() * d.x() + d.y() * d.y() + d.z() * d.z(), static_cast<ParticleId>(j));
    }
    std::sort(expected.begin(), expected.end());
    const ProbeNeighbourhood& nb = g.probes[p];
    ASSERT_LE(nb.j.size(), expected.size());
    for (std::size_t q = 0; q < nb.j.size(); ++q) {
      ASSERT_EQ(nb.j[q], expected[q].second) << "probe " << probes[p] << " position " << q;
      ASSERT_EQ(nb.d2[q], expected[q].first);
    }
  }
}

TEST(Sweep, GridDoublesExactlyEveryOctaveAndSpansTheProbes) {
  Study s(smallStudy());
  const SweepGeometry& g = s.geometry();
  const auto m = static_cast<std::size_t>(g.grid.perOctave());
  EXPECT_EQ(g.grid.mainSize(), 120U);
  EXPECT_GT(g.grid.size(), g.grid.mainSize());  // the extension towards 99 % of N
  for (std::size_t b = 0; b + m < g.grid.bounds().size(); ++b) EXPECT_EQ(g.grid.bounds()[b + m], 2.0 * g.grid.bounds()[b]);
  for (std::size_t k = 0; k + 1 < g.grid.size(); ++k) {
    EXPECT_EQ(g.grid.cellOf(g.grid.h(k)), k);
    EXPECT_EQ(g.grid.cellOf(std::sqrt(g.grid.h(k) * g.grid.h(k + 1))), k);
  }
  // From about one neighbour (for the probe with the closest neighbour) to 50 % of N and beyond.
  // The probe with the largest h at 50 % (the outermost) has about half of N at the main grid's top.
  std::uint32_t fewest = UINT32_MAX, outermost = UINT32_MAX;
  for (const auto& nb : g.probes) {
    fewest = std::min(fewest, nb.inside[0]);
    outermost = std::min(outermost, nb.inside[g.grid.mainSize() - 1]);
  }
  EXPECT_LE(fewest, 1U);
  EXPECT_GE(outermost, 0.4 * 1500);
  EXPECT_LE(outermost, 0.6 * 1500);
  // The extension reaches 99 % of N for every probe.
  for (const auto& nb : g.probes) EXPECT_GE(nb.inside[g.grid.size() - 1], 0.99 * 1499);
}

TEST(Sweep, DensityTableMatchesOracleAtEveryGridValue) {
  Study s(smallStudy());
  const DensityTable& t = s.densities();
  const ParticleSet& ps = s.particles();
  const HGrid& grid = s.geometry().grid;
  for (std::size_t k = 0; k < grid.size(); k += 7) {
    const std::vector<double> rho =
        oracle::density(ps.positions(), ps.masses(), std::vector<double>(ps.size(), grid.h(k)));
    for (std::size_t j = 0; j < ps.size(); j += 13)
      EXPECT_NEAR(std::exp(t.lnRhoAt(k, j)) / rho[j], 1.0, 1e-12) << "k " << k << " j " << j;
  }
}

// Unequal masses take the weighted binning (equal ones are binned unweighted and scaled per bin).
TEST(Sweep, DensityTableWithUnequalMassesMatchesOracle) {
  Study s(smallStudy());
  const HGrid& grid = s.geometry().grid;
  const Positions& x = s.particles().positions();
  Eigen::VectorXd m(x.cols());
  for (Eigen::Index j = 0; j < m.size(); ++j) m[j] = 1e-3 * (1.0 + 0.5 * std::sin(0.7 * static_cast<double>(j)));
  const ParticleSet ps(x, m);
  const DensityTable t = buildDensityTable(ps, grid);
  for (std::size_t k = 0; k < grid.size(); k += 7) {
    const std::vector<double> rho = oracle::density(x, m, std::vector<double>(ps.size(), grid.h(k)));
    for (std::size_t j = 0; j < ps.size(); j += 13)
      EXPECT_NEAR(std::exp(t.lnRhoAt(k, j)) / rho[j], 1.0, 1e-12) << "k " << k << " j " << j;
  }
}

// Every kernel's table (moments on every piece edge) against the O(N²) oracle, which writes each kernel
// again: exact at the grid values, not interpolated; and its slope against finite differences.
TEST(Sweep, DensityTableOfEveryKernelMatchesOracle) {
  Study s(smallStudy());
  const HGrid& grid = s.geometry().grid;
  const Positions& x = s.particles().positions();
  Eigen::VectorXd m(x.cols());
  for (Eigen::Index j = 0; j < m.size(); ++j) m[j] = 1e-3 * (1.0 + 0.5 * std::sin(0.7 * static_cast<double>(j)));
  for (const ParticleSet& ps : {ParticleSet::equalMass(x, 1.0), ParticleSet(x, m)}) {
    for (const KernelKind kernel : kKernelKinds) {
      const DensityTable t = buildDensityTable(ps, grid, kernel);
      double worst = 0.0, worstSlope = 0.0;
      // Every 19th grid value, offset per kernel so that together they visit most of the grid.
      for (std::size_t k = static_cast<std::size_t>(kernel) * 3; k < grid.size(); k += 19) {
        const std::vector<double> rho =
            oracle::density(x, ps.masses(), std::vector<double>(ps.size(), grid.h(k)), kernel);
        for (std::size_t j = 0; j < ps.size(); j += 13) worst = std::max(worst, std::abs(std::exp(t.lnRhoAt(k, j)) / rho[j] - 1.0));
      }
      const double eps = 1e-6;
      for (std::size_t k = 3 + static_cast<std::size_t>(kernel) * 5; k < grid.size(); k += 61) {
        const auto at = [&](double h) { return oracle::density(x, ps.masses(), std::vector<double>(ps.size(), h), kernel); };
        const std::vector<double> up = at(grid.h(k) * (1 + eps)), down = at(grid.h(k) * (1 - eps));
        for (std::size_t j = 0; j < ps.size(); j += 37) {
          const double fd = (std::log(up[j]) - std::log(down[j])) / (std::log1p(eps) - std::log1p(-eps));
          worstSlope = std::max(worstSlope, std::abs(t.slopeAt(k, j) - fd) / (1.0 + std::fabs(fd)));
        }
      }
      RecordProperty("worst_" + kernelName(kernel), ::testing::PrintToString(worst));
      EXPECT_LT(worst, 1e-12) << kernelName(kernel);  // 5e-15 (M5, M6) … 3e-13 (C4, C6) measured
      EXPECT_LT(worstSlope, 1e-6) << kernelName(kernel);
    }
  }
}

TEST(Sweep, DensitySlopeMatchesFiniteDifferences) {
  Study s(smallStudy());
  const DensityTable& t = s.densities();
  const ParticleSet& ps = s.particles();
  const HGrid& grid = s.geometry().grid;
  const double eps = 1e-6;
  for (std::size_t k = 3; k < grid.size(); k += 11) {
    const auto lnRho = [&](double h) {
      return oracle::density(ps.positions(), ps.masses(), std::vector<double>(ps.size(), h));
    };
    const std::vector<double> up = lnRho(grid.h(k) * (1 + eps)), down = lnRho(grid.h(k) * (1 - eps));
    for (std::size_t j = 0; j < ps.size(); j += 37) {
      const double fd = (std::log(up[j]) - std::log(down[j])) / (std::log1p(eps) - std::log1p(-eps));
      EXPECT_NEAR(t.slopeAt(k, j), fd, 1e-6 * (1.0 + std::fabs(fd))) << "k " << k << " j " << j;
    }
  }
}

// On the grid the sweep is eq. (3) with one h for all particles, exactly: the oracle to 1e-12 of Σ|terms|.
TEST(Sweep, FieldOnGridMatchesOracle) {
  Study s(smallStudy());
  const SweepGeometry& g = s.geometry();
  s.pressure();
  const SweepContext c{s.particles(), g, s.densities(), s.pressure(), Polytrope{5.0 / 3.0}};
  for (std::size_t k = 0; k < g.grid.size(); k += 9) {
    const oracle::Field o = oracle::pressureField(s.particles().positions(), s.particles().masses(),
                                                  std::vector<double>(s.particles().size(), g.grid.h(k)), 5.0 / 3.0);
    for (std::size_t p = 0; p < g.probes.size(); ++p) {
      const ParticleId i = g.probes[p].id;
      EXPECT_LE((sweepFieldOnGrid(c, p, k) - o.value.col(i)).norm(), 1e-12 * o.scale[i]) << "k " << k << " p " << p;
      EXPECT_EQ(g.probes[p].inside[k], o.neighbours[i]);
    }
  }
}

// A table built in parts (a Study's: the main grid, then as far as something reads) has the whole table's
// bits wherever it is filled, and nothing reads past its end.
// The small study's tables: its P/ρ² whole, and built over the grid values below `upTo` only.
struct PartTables {
  explicit PartTables(std::size_t upTo)
      : g(s.geometry()), d(s.densities()), whole(buildPressureTable(d, eos)),
        part(buildPressureTable(d, eos, {}, PressureTable{}, upTo)) {}
  Study s{smallStudy()};
  const SweepGeometry& g;
  const DensityTable& d;
  const Polytrope eos{5.0 / 3.0};
  const PressureTable whole;
  PressureTable part;
};

TEST(Sweep, PressureTableBuiltInPartsHasTheWholeTablesBits) {
  PartTables t(13);
  auto& [s, g, d, eos, whole, part] = t;
  ASSERT_EQ(whole.filled, g.grid.size());
  const auto sameAsWhole = [&] {
    const std::size_t n = part.layout.index(part.filled - 1, part.layout.n - 1) + 1;
    return std::equal(part.a.begin(), part.a.begin() + static_cast<std::ptrdiff_t>(n), whole.a.begin());
  };
  EXPECT_EQ(part.filled, 16U);  // whole blocks of kSweepBlock grid values
  EXPECT_TRUE(sameAsWhole());
  const SweepContext c{s.particles(), g, d, part, eos};
  const SweepContext w{s.particles(), g, d, whole, eos};
  EXPECT_THROW((void)sweepFieldOnGrid(c, 0, 16), std::logic_error);
  EXPECT_THROW((void)sweepFieldAt(c, 0, std::sqrt(g.grid.h(15) * g.grid.h(16))), std::logic_error);  // reads h_16
  const double inside = std::sqrt(g.grid.h(14) * g.grid.h(15));
  for (std::size_t p = 0; p < g.probes.size(); ++p) {
    EXPECT_EQ(sweepFieldAt(c, p, inside), sweepFieldAt(w, p, inside)) << p;
    EXPECT_EQ(sweepFieldOnGrid(c, p, 15), sweepFieldOnGrid(w, p, 15)) << p;
  }
  for (const std::size_t upTo : {40UL, 41UL, 40UL, 1000000UL}) {
    const std::size_t before = part.filled;
    extendPressureTable(part, d, eos, upTo);
    EXPECT_EQ(part.filled, std::max(before, std::min<std::size_t>(g.grid.size(), (upTo + 7) / 8 * 8))) << upTo;
    EXPECT_TRUE(sameAsWhole()) << upTo;
  }
}

// The curves ask for P/ρ² block by block as they run, and for nothing past their last block; their bits are
// those of the whole table's.
TEST(Sweep, CurvesReadThePressureTableOnlyAsFarAsTheyRun) {
  PartTables t(smallStudy().hValues);  // the main grid
  auto& [s, g, d, eos, whole, part] = t;
  ASSERT_EQ(part.filled, (g.grid.mainSize() + 7) / 8 * 8);
  std::size_t asked = 0;
  const std::function<void(std::size_t)> need = [&](std::size_t k) {
    asked = std::max(asked, k);
    extendPressureTable(part, d, eos, k);
  };
  SweepContext c{s.particles(), g, d, part, eos};
  c.needPressure = &need;
  const PlummerModel model(0.25);
  const std::vector<ProbeCurves> got = computeCurves(c, model);
  const std::vector<ProbeCurves> want = computeCurves(SweepContext{s.particles(), g, d, whole, eos}, model);
  std::size_t longest = 0;
  for (std::size_t p = 0; p < want.size(); ++p) {
    ASSERT_EQ(got[p].curve.computed, want[p].curve.computed) << p;
    EXPECT_EQ(got[p].curve.eR, want[p].curve.eR) << p;
    EXPECT_EQ(got[p].curve.tailBound, want[p].curve.tailBound) << p;
    longest = std::max(longest, want[p].curve.computed);
  }
  EXPECT_EQ(asked, std::min(g.grid.size(), (longest + 7) / 8 * 8));
  EXPECT_LT(part.filled, g.grid.size()) << "every curve ends before the grid does here";
}

// Between grid values ρ is interpolated; the field there is checked against direct evaluation.
// With about 26 grid values per doubling of h (the default 200 values at N = 10⁴ give ~28), the
// interpolation error falls below 1e-6 of Σ|terms|; it shrinks as the cube of the spacing.
TEST(Sweep, FieldBetweenGridValuesIsCloseToDirectEvaluation) {
  Study s(smallStudy());
  ASSERT_GE(s.geometry().grid.perOctave(), 24);
  const SweepGeometry& g = s.geometry();
  const SweepContext c{s.particles(), g, s.densities(), s.pressure(), Polytrope{5.0 / 3.0}};
  double worst = 0.0;
  for (std::size_t k = 1; k + 1 < g.grid.size(); k += 9) {
    const double h = g.grid.h(k) * std::pow(2.0, 0.37 / g.grid.perOctave());
    const FieldEstimate direct = sphPressureField(s.particles(), Polytrope{5.0 / 3.0}, UniformH{h}, s.probes().ids);
    const oracle::Field o = oracle::pressureField(s.particles().positions(), s.particles().masses(),
                                                  std::vector<double>(s.particles().size(), h), 5.0 / 3.0);
    for (std::size_t p = 0; p < g.probes.size(); ++p) {
      const Vec3 d = direct.field.col(static_cast<Eigen::Index>(p));
      const double rel = (sweepFieldAt(c, p, h) - d).norm() / o.scale[g.probes[p].id];
      worst = std::max(worst, rel);
      EXPECT_EQ(sweepNeighbours(g, p, h), direct.neighbours[p]);
    }
    // At a grid value the interpolation returns the node itself.
    for (std::size_t p = 0; p < g.probes.size(); ++p)
      EXPECT_LE((sweepFieldAt(c, p, g.grid.h(k)) - sweepFieldOnGrid(c, p, k)).norm(),
                1e-14 * sweepFieldOnGrid(c, p, k).norm() + 1e-300);
  }
  RecordProperty("worst_interpolation_error", ::testing::PrintToString(worst));
  EXPECT_LT(worst, 1e-6) << "relative to the sum of |terms|";
}

// The refined optimum is the minimum of the exact E(h) to 1e-3 relative: a direct scan of ±0.6 % around
// it, in steps of 2e-4, finds no better h further than 1e-3 away.
TEST(Sweep, OptimaAreRefinedToATenthOfAPercent) {
  Study s(smallStudy());
  const auto& opt = s.optima();
  const auto& cv = s.curves();
  const ProbeSet& pr = s.probes();
  int checked = 0;
  for (std::size_t p = 0; p < opt.size(); ++p) {
    for (const Optimum* o : {&opt[p].byEr, &opt[p].byEmod}) {
      if ((o->flags & (kOptimumAtLowEdge | kOptimumAtHighEdge | kOptimumUndefined)) != 0U) continue;
      const bool byEr = o == &opt[p].byEr;
      double bestH = o->h, bestE = INFINITY;
      for (int i = -30; i <= 30; ++i) {
        const double h = o->h * (1.0 + 2e-4 * i);
        const FieldEstimate f = sphPressureField(s.particles(), Polytrope{5.0 / 3.0}, UniformH{h}, {pr.ids[p]});
        const ErrorTerms t = decomposeError(cv[p].exact, f.field.col(0));
        const double e = byEr ? t.eR : t.eMod;
        if (e < bestE) {
          bestE = e;
          bestH = h;
        }
      }
      EXPECT_LE(std::fabs(bestH / o->h - 1.0), 1e-3 + 1e-12) << "probe " << p << (byEr ? " E_r" : " E_mod");
      // The reported errors (ρ interpolated between grid values) against direct evaluation at that h.
      const FieldEstimate f = sphPressureField(s.particles(), Polytrope{5.0 / 3.0}, UniformH{o->h}, {pr.ids[p]});
      const ErrorTerms direct = decomposeError(cv[p].exact, f.field.col(0));
      EXPECT_NEAR(o->errors.eR, direct.eR, 1e-6);
      EXPECT_NEAR(o->errors.eMod, direct.eMod, 1e-6);
      EXPECT_EQ(o->nNgb, f.neighbours[0]);
      ++checked;
    }
  }
  EXPECT_GT(checked, 12);
}

TEST(Sweep, OptimumIsNoWorseThanAnyGridValue) {
  Study s(smallStudy());
  for (std::size_t p = 0; p < s.optima().size(); ++p) {
    const ErrorCurve& c = s.curves()[p].curve;
    for (std::size_t k = 0; k < c.computed; ++k) {
      if (!std::isnan(c.eR[k])) {
        EXPECT_LE(s.optima()[p].byEr.errors.eR, c.eR[k] * (1 + 1e-9));
      }
      if (!std::isnan(c.eMod[k])) {
        EXPECT_LE(s.optima()[p].byEmod.errors.eMod, c.eMod[k] * (1 + 1e-9));
      }
    }
  }
}

TEST(Sweep, DoubleKernelTakesModulusAndDirectionFromTheirOwnKernels) {
  Study s(smallStudy());
  const SweepGeometry& g = s.geometry();
  const SweepContext c{s.particles(), g, s.densities(), s.pressure(), Polytrope{5.0 / 3.0}};
  const std::size_t k = g.grid.mainSize() / 2;
  const std::size_t kDir = k + static_cast<std::size_t>(g.grid.perOctave());  // h_dir = 2 h_mod exactly
  for (std::size_t p = 0; p < g.probes.size(); ++p) {
    const Vec3 exact = s.curves()[p].exact;
    const DoubleKernelEstimate d = doubleKernelAt(c, p, exact, g.grid.h(k), g.grid.h(kDir));
    const Vec3 mod = sweepFieldOnGrid(c, p, k), dir = sweepFieldOnGrid(c, p, kDir);
    EXPECT_NEAR(d.field.norm(), mod.norm(), 1e-13 * mod.norm());
    EXPECT_NEAR(d.field.normalized().dot(dir.normalized()), 1.0, 1e-13);
    EXPECT_EQ(d.nNgbDir, g.probes[p].inside[kDir]);
  }
}

TEST(Sweep, AProbeAtTheCentreHasAnUndefinedFlaggedOptimum) {
  Positions x = samplePlummer(PlummerModel(0.25), 500, 43);
  x.col(7) = Vec3::Zero();
  StudyParams p = smallStudy();
  p.probes = ExplicitProbes{{7, 8}};
  Study s(p);
  s.setParticles(x);
  const Optimum& o = s.optima()[0].byEr;
  EXPECT_TRUE((o.flags & kOptimumUndefined) != 0U);
  EXPECT_TRUE((o.flags & kExactZero) != 0U);
  EXPECT_TRUE(std::isnan(o.h) && std::isnan(o.errors.eR) && std::isnan(o.errors.eMod));
  EXPECT_EQ(optimumFlagNames(o.flags), "undefined|exact_zero");
  EXPECT_FALSE(std::isnan(s.optima()[1].byEr.h));  // the other probe is unaffected
}

TEST(Study, EachParameterRecomputesOnlyWhatDependsOnIt) {
  Study s(smallStudy());
  s.doubleKernel();
  const StageCounts first = s.counts();
  EXPECT_EQ(first.particles, 1);
  EXPECT_EQ(first.densities, 1);
  EXPECT_EQ(first.optima, 1);
  s.doubleKernel();  // nothing changed: nothing recomputed
  EXPECT_EQ(s.counts().optima, 1);
  EXPECT_EQ(s.counts().doubleKernel, 1);

  StudyParams p = s.params();
  p.gamma = 1.4;
  s.setParams(p);
  s.doubleKernel();
  StageCounts c = s.counts();
  EXPECT_EQ(c.particles, 1);
  EXPECT_EQ(c.probes, 1);
  EXPECT_EQ(c.geometry, 1);   // no neighbour search
  EXPECT_EQ(c.densities, 1);  // no density: ρ does not depend on γ
  EXPECT_EQ(c.pressure, 2);
  EXPECT_EQ(c.curves, 2);
  EXPECT_EQ(c.optima, 2);
  EXPECT_EQ(c.doubleKernel, 2);

  p.ratio = std::cbrt(2.0);
  s.setParams(p);
  s.doubleKernel();
  c = s.counts();
  EXPECT_EQ(c.optima, 2);  // no h_opt search
  EXPECT_EQ(c.doubleKernel, 3);

  p.modulus = ModulusFromCount{150};
  s.setParams(p);
  s.doubleKernel();
  EXPECT_EQ(s.counts().optima, 2);
  EXPECT_EQ(s.counts().doubleKernel, 4);

  p.hValues = 40;
  s.setParams(p);
  s.optima();
  c = s.counts();
  EXPECT_EQ(c.particles, 1);
  EXPECT_EQ(c.geometry, 2);
  EXPECT_EQ(c.neighbourhoods, 1);  // the same probes: N_n recounted on the new grid, no distance sorted
  EXPECT_EQ(c.densities, 2);

  p.rc = 0.5;
  s.setParams(p);
  s.optima();
  EXPECT_EQ(s.counts().particles, 2);
}

TEST(Sweep, OneAndTwoThreadsGiveIdenticalBits) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  Study one(smallStudy());
  one.optima();
  omp_set_num_threads(2);
  Study two(smallStudy());
  two.optima();
  omp_set_num_threads(saved);
  EXPECT_EQ(one.densities().lnRho, two.densities().lnRho);
  for (std::size_t p = 0; p < one.curves().size(); ++p) {
    const auto& a = one.curves()[p].curve.eR;
    const auto& b = two.curves()[p].curve.eR;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k])));
    EXPECT_EQ(one.optima()[p].byEr.h, two.optima()[p].byEr.h);
    EXPECT_EQ(one.optima()[p].byEmod.h, two.optima()[p].byEmod.h);
  }
}

}  // namespace
}  // namespace sphx

namespace sphx {
namespace {

// A cancel inside the density stage stops it, keeps the stages before it, and leaves nothing stale:
// the next call computes the same table as a study that was never cancelled.
TEST(Study, CancelInsideAStageThrowsAndKeepsNothingHalfDone) {
  StudyParams p;
  p.n = 3000;
  p.hValues = 40;
  Study study(p);
  (void)study.geometry();
  int polls = 0;
  study.setCancelCheck([&polls] { return ++polls > 5; });  // cancel a few iterations into the stage
  EXPECT_THROW((void)study.densities(), Cancelled);
  EXPECT_GT(polls, 5);
  EXPECT_EQ(study.counts().densities, 0);
  EXPECT_EQ(study.counts().geometry, 1);
  study.setCancelCheck({});
  const DensityTable& after = study.densities();
  Study fresh(p);
  EXPECT_EQ(after.lnRho, fresh.densities().lnRho);
  EXPECT_EQ(study.counts().geometry, 1);  // the geometry was kept
  EXPECT_EQ(study.counts().densities, 1);
}

}  // namespace
}  // namespace sphx
