// The reported E_r-optimal h is the global minimiser of E_r over all h > 0, held to a dense brute-force
// scan of eq. (3) that shares no code with the sweep (oracle::UniformHScan: every pair summed at every h).
// The scan runs over 2500 log-spaced h from below every probe's first neighbour to eight times the largest
// pair distance (every particle inside every support, and far beyond), and its lowest points are refined by golden-section
// search, so its minimum is within a small fraction of a percent of the true one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "oracle/brute_force.hpp"
#include "sphx/sampler.hpp"
#include "sphx/study.hpp"

namespace sphx {
namespace {

double relativeError(const Vec3& e, const Vec3& a) { return (e - a).norm() / e.norm(); }

struct BruteMinimum {
  double h = 0.0;
  double eR = HUGE_VAL;
  std::size_t neighbours = 0;
  std::vector<std::pair<double, double>> signChanges;  // scan intervals where |e| − |a| changes sign
};

// The dense scan's minimum of E_r for every probe, each refined by golden-section search around its three
// lowest local minima on the scan.
std::vector<BruteMinimum> bruteMinima(const oracle::UniformHScan& scan, const std::vector<Vec3>& exact,
                                      std::size_t values) {
  const double lo = 0.45 * scan.smallestProbeDistance(), hi = 8.0 * scan.largestDistance();
  std::vector<double> h(values);
  for (std::size_t k = 0; k < values; ++k)
    h[k] = lo * std::pow(hi / lo, static_cast<double>(k) / static_cast<double>(values - 1));
  std::vector<std::vector<double>> e(exact.size(), std::vector<double>(values));
  std::vector<std::vector<double>> sigma(exact.size(), std::vector<double>(values));
#pragma omp parallel for schedule(dynamic, 4)
  for (std::size_t k = 0; k < values; ++k) {
    const std::vector<Vec3> f = scan.fieldAt(h[k]);
    for (std::size_t p = 0; p < exact.size(); ++p) {
      e[p][k] = relativeError(exact[p], f[p]);
      sigma[p][k] = exact[p].norm() - f[p].norm();
    }
  }
  std::vector<BruteMinimum> out(exact.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < exact.size(); ++p) {
    std::vector<std::size_t> minima;
    for (std::size_t k = 1; k + 1 < values; ++k)
      if (e[p][k] <= e[p][k - 1] && e[p][k] <= e[p][k + 1]) minima.push_back(k);
    std::sort(minima.begin(), minima.end(), [&](std::size_t a, std::size_t b) { return e[p][a] < e[p][b]; });
    minima.resize(std::min<std::size_t>(minima.size(), 3));
    BruteMinimum& best = out[p];
    for (std::size_t k = 0; k < values; ++k)
      if (e[p][k] < best.eR) best = {h[k], e[p][k], 0, {}};
    const auto at = [&](double hh) { return relativeError(exact[p], scan.fieldAtProbe(p, hh)); };
    for (const std::size_t k : minima) {
      double a = std::log(h[k - 1]), b = std::log(h[k + 1]);
      const double g = 0.5 * (std::sqrt(5.0) - 1.0);
      double c = b - g * (b - a), d = a + g * (b - a), fc = at(std::exp(c)), fd = at(std::exp(d));
      for (int it = 0; it < 30; ++it) {
        if (fc < fd) {
          b = d;
          d = c;
          fd = fc;
          c = b - g * (b - a);
          fc = at(std::exp(c));
        } else {
          a = c;
          c = d;
          fc = fd;
          d = a + g * (b - a);
          fd = at(std::exp(d));
        }
      }
      for (const auto& [x, f] : {std::pair{c, fc}, std::pair{d, fd}})
        if (f < best.eR) best = {std::exp(x), f, 0, {}};
    }
    best.neighbours = scan.neighboursAt(p, best.h);
    for (std::size_t k = 0; k + 1 < values; ++k)
      if (sigma[p][k] * sigma[p][k + 1] < 0.0) best.signChanges.emplace_back(h[k], h[k + 1]);
  }
  return out;
}

struct Case {
  std::string name;
  std::size_t n;
  double rc, gamma;
  std::uint64_t seed;
  std::vector<double> radii;  // probes: the particle nearest to each r/r_c (repeats take the next nearest)
  KernelKind kernel = KernelKind::M4;
};

struct Checked {
  std::size_t probes = 0, failures = 0, tail = 0, nearlyAll = 0, fewNeighbours = 0;
};

// The sweep's E_r optimum of every probe against the brute force: E_r there (by the brute force) is within
// 1e-3 relative of the scan's minimum, and the reported E_r is the brute force's at the reported h.
Checked checkAgainstBruteForce(const Positions& x, double rc, double gamma, const IdList& ids,
                               std::size_t hValues = 200, KernelKind kernel = KernelKind::M4) {
  StudyParams params;
  params.kernel = kernel;
  params.hValues = hValues;
  params.rc = rc;
  params.gamma = gamma;
  params.probes = ExplicitProbes{ids};
  Study study(params);
  study.setParticles(x);
  const auto& optima = study.optima();
  const oracle::UniformHScan scan(x, study.particles().masses(), {ids.begin(), ids.end()}, gamma, 1.0, kernel);
  const std::vector<Vec3> exact = scan.exactPlummer(rc, 1.0);
  const std::vector<BruteMinimum> brute = bruteMinima(scan, exact, 2500);
  Checked c;
  const std::size_t n = static_cast<std::size_t>(x.cols());
  for (std::size_t p = 0; p < ids.size(); ++p) {
    const Optimum& o = optima[p].byEr;
    const double atReported = std::isfinite(o.h) ? relativeError(exact[p], scan.fieldAtProbe(p, o.h)) : HUGE_VAL;
    ++c.probes;
    c.tail += brute[p].neighbours * 2 > n;
    c.nearlyAll += 100 * brute[p].neighbours >= 99 * (n - 1);
    c.fewNeighbours += brute[p].neighbours <= 3;
    const bool global = atReported <= brute[p].eR * (1.0 + 1e-3) + 1e-12;
    const bool consistent = std::fabs(o.errors.eR - atReported) <= 1e-3 * atReported + 1e-9;
    if (!global || !consistent) ++c.failures;
    EXPECT_TRUE(global) << "probe " << ids[p] << " (r/r_c = " << x.col(ids[p]).norm() / rc << "): reported h "
                        << o.h << " (" << o.nNgb << " neighbours, E_r " << atReported << " by brute force), but E_r = "
                        << brute[p].eR << " at h = " << brute[p].h << " (" << brute[p].neighbours << " neighbours)";
    EXPECT_TRUE(consistent) << "probe " << ids[p] << ": reported E_r " << o.errors.eR << ", brute force " << atReported;
    // Every sign change of |e| − |a| on the scan holds a reported crossing, where E_mod is within the
    // interpolation's error (README: at about 26 grid values per doubling of h; coarser grids are looser).
    if (hValues < 200) continue;
    const std::vector<Crossing>& cross = optima[p].crossings;
    for (const auto& [a, b] : brute[p].signChanges) {
      const bool found = std::any_of(cross.begin(), cross.end(),
                                     [&](const Crossing& y) { return y.h >= a * (1 - 1e-9) && y.h <= b * (1 + 1e-9); });
      EXPECT_TRUE(found) << "probe " << ids[p] << ": |a| crosses |e| between h = " << a << " and " << b
                         << ", but no crossing is reported there";
    }
    for (const Crossing& y : cross) {
      const Vec3 f = scan.fieldAtProbe(p, y.h);
      EXPECT_LT(std::fabs(f.norm() - exact[p].norm()), 1e-4 * exact[p].norm())
          << "probe " << ids[p] << " at h " << y.h << ": E_mod " << std::fabs(f.norm() - exact[p].norm()) / exact[p].norm();
    }
    EXPECT_GE(cross.size(), brute[p].signChanges.size()) << "probe " << ids[p];
    // The tail bound: beyond the last h evaluated, |a(h)| never exceeds it (eq. (3) by brute force).
    const ErrorCurve& cv = study.curves()[p].curve;
    // The grid ends four doublings past every particle inside the support; only the outermost particles of a
    // sample (|e| tiny, r/r_c beyond 20) could need more, and then must say so.
    if (!cv.proven) {
      EXPECT_GT(x.col(ids[p]).norm() / rc, 20.0) << "probe " << ids[p] << ": the tail bound must hold at the end";
      EXPECT_NE(o.flags & kOptimumUnproven, 0U) << "probe " << ids[p];
      continue;
    }
    const double hEnd = study.geometry().grid.h(cv.computed - 1);
    for (int i = 0; i <= 8; ++i) {
      const double h = hEnd * std::pow(16.0 * scan.largestDistance() / hEnd, i / 8.0);
      const Vec3 f = scan.fieldAtProbe(p, h);
      EXPECT_LE(f.norm(), cv.tailBound) << "probe " << ids[p] << " at h " << h;
      EXPECT_GE(relativeError(exact[p], f), o.errors.eR) << "probe " << ids[p] << " at h " << h;
    }
  }
  return c;
}

IdList nearestToRadii(const Positions& x, double rc, const std::vector<double>& radii) {
  IdList ids;
  for (const double s : radii) {
    std::size_t best = 0;
    double bestD = HUGE_VAL;
    for (std::size_t j = 0; j < static_cast<std::size_t>(x.cols()); ++j) {
      const double d = std::fabs(x.col(static_cast<Eigen::Index>(j)).norm() / rc - s);
      if (d < bestD && std::find(ids.begin(), ids.end(), j) == ids.end()) {
        bestD = d;
        best = j;
      }
    }
    ids.push_back(static_cast<ParticleId>(best));
  }
  return ids;
}

class GlobalOptimum : public ::testing::TestWithParam<Case> {};

TEST_P(GlobalOptimum, ReportedOptimumIsTheGlobalMinimumOfADenseBruteForceScan) {
  const Case& k = GetParam();
  const Positions x = samplePlummer(PlummerModel(k.rc), k.n, k.seed);
  const Checked c = checkAgainstBruteForce(x, k.rc, k.gamma, nearestToRadii(x, k.rc, k.radii), 200, k.kernel);
  RecordProperty("probes", std::to_string(c.probes));
  RecordProperty("descending_tail", std::to_string(c.tail));
  EXPECT_EQ(c.failures, 0U) << "of " << c.probes << " probes";
  if (k.name == "paper" || k.name == "paper_wendland_c6") {
    EXPECT_GT(c.tail, 0U) << "the paper's setting has outer probes whose optimum lies past 50 % of N";
  }
  if (k.name == "far_out") {
    EXPECT_GT(c.nearlyAll, 0U) << "a probe far out has its optimum past 99 % of N inside";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Samples, GlobalOptimum,
    ::testing::Values(Case{"paper", 1000, 0.25, 5.0 / 3.0, 1, {0, 0, 0, 1, 1, 1, 2, 2, 2, 2, 2, 2}},
                      Case{"far_out", 800, 1.0, 1.4, 5, {0.5, 2, 3, 5, 6, 8, 10}},
                      Case{"stiff", 600, 0.5, 2.5, 9, {0, 1, 2, 4}},
                      Case{"soft", 700, 0.25, 1.1, 23, {0, 1, 1, 2, 3}},
                      // Every other kernel (issue 14): its support ζh in the grid, the counts and the scan, its
                      // pieces' boundaries as events, its own tail bound.
                      Case{"paper_m5", 600, 0.25, 5.0 / 3.0, 3, {0, 1, 1, 2, 2, 2}, KernelKind::M5},
                      Case{"stiff_m6", 500, 0.5, 2.5, 9, {0, 1, 2, 4}, KernelKind::M6},
                      Case{"soft_wendland_c2", 500, 0.25, 1.1, 23, {0, 1, 2, 3}, KernelKind::WendlandC2},
                      Case{"far_out_wendland_c4", 500, 1.0, 1.4, 5, {0.5, 2, 5, 8}, KernelKind::WendlandC4},
                      Case{"paper_wendland_c6", 800, 0.25, 5.0 / 3.0, 1, {0, 1, 1, 2, 2, 2}, KernelKind::WendlandC6}),
    [](const ::testing::TestParamInfo<Case>& param) { return param.param.name; });

// A few-neighbour dip: with one to three neighbours, E_r can fall sharply between two grid values where a
// single pair term's modulus crosses the exact one. Every particle of a small sample is a probe; those whose
// brute-force optimum has at most three neighbours must exist, and be found.
class GlobalOptimumFewNeighbours : public ::testing::TestWithParam<std::pair<std::size_t, KernelKind>> {};

TEST_P(GlobalOptimumFewNeighbours, DipsBetweenGridValuesAreFound) {
  const Positions x = samplePlummer(PlummerModel(0.25), 300, 2);
  IdList ids(300);
  for (std::size_t j = 0; j < ids.size(); ++j) ids[j] = static_cast<ParticleId>(j);
  const Checked c = checkAgainstBruteForce(x, 0.25, 5.0 / 3.0, ids, GetParam().first, GetParam().second);
  EXPECT_GT(c.fewNeighbours, 0U) << "the sample has a probe whose optimum has at most three neighbours";
  EXPECT_EQ(c.failures, 0U) << "of " << c.probes << " probes";
}

// The default grid (about 28 values per doubling of h), and a coarse one (about 7) on which more dips fall
// between grid values; the B-splines with three pieces, whose inner boundaries are events too.
INSTANTIATE_TEST_SUITE_P(Grids, GlobalOptimumFewNeighbours,
                         ::testing::Values(std::pair{std::size_t{200}, KernelKind::M4},
                                           std::pair{std::size_t{50}, KernelKind::M4},
                                           std::pair{std::size_t{50}, KernelKind::M5},
                                           std::pair{std::size_t{50}, KernelKind::M6}),
                         [](const auto& param) {
                           return std::to_string(param.param.first) + "_" +
                                  std::string(param.param.second == KernelKind::M4   ? "m4"
                                              : param.param.second == KernelKind::M5 ? "m5"
                                                                                     : "m6");
                         });

}  // namespace
}  // namespace sphx
