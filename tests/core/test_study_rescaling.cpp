// The total mass M and K are exact rescalings of a study (issue 15): moving them reruns no stage, and
// what the study hands out equals a full computation at that M and K (a sample with masses M/N, its
// neighbour search, densities and P/ρ² = K ρ^(γ−2) built from the free functions, as the study computed
// before) to rounding, measured against the size of the terms that cancel in eq. (3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "sphx/kernel.hpp"
#include "sphx/sampler.hpp"
#include "sphx/study.hpp"

namespace sphx {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// The density stage's accuracy (Sweep.DensityTableMatchesOracleAtEveryGridValue: ρ within 1e-12 of a
// direct sum; its cubic in 1/h of distance moments cancels for some particles): two tables of ln ρ, one
// at M and one at M = 1 shifted by ln M, lie within twice that of each other.
constexpr double kDensityAccuracy = 1e-12;
// What rounding adds to a term m_j (A_i + A_j) ∂W/∂r of eq. (3) beyond its densities, in units of ε|term|:
// A = K exp((γ−2) ln ρ) within 4 ulp on each side (libmvec, vector_math.hpp), the masses, the factor
// K M^(γ−1) and the products. The sum adds up to ε/2 of each partial sum on each side.
constexpr double kRound = 16.0;
// The exact field: K γ ρ^(γ−2) ∇ρ at M against K M^(γ−1) times the one at M = 1, a few pow and products.
constexpr double kExactUlps = 8.0;
// What Brent's method resolves in h (findOptima): a few-ulp change of the curve may move an iterate.
constexpr double kSearch = 1e-6;

struct Normalisation {
  double mass, K;
};
constexpr Normalisation kMoves[] = {{3.7, 1.0}, {1.0, 0.42}, {3.7, 0.42}};
constexpr double kGammas[] = {5.0 / 3.0, 1.4};

StudyParams unitStudy(double gamma) {
  StudyParams p;
  p.n = 1500;
  p.rc = 0.25;
  p.seed = 41;
  p.gamma = gamma;
  p.probes = ShellProbes{4};
  p.hValues = 120;
  return p;
}

StudyParams moved(StudyParams p, const Normalisation& m) {
  p.mass = m.mass;
  p.K = m.K;
  return p;
}

std::string describe(const StudyParams& p) {
  return "gamma " + std::to_string(p.gamma) + ", M " + std::to_string(p.mass) + ", K " + std::to_string(p.K);
}

// Everything at M and K directly from the free functions: no rescaling anywhere.
struct FullComputation {
  explicit FullComputation(const StudyParams& p)
      : eos{p.gamma, p.K},
        particles(ParticleSet::equalMass(samplePlummer(PlummerModel(p.rc, p.mass), p.n, p.seed), p.mass)),
        probes(selectProbes(particles.positions(), p.rc, p.probes)),
        geometry(buildSweepGeometry(particles, probes.ids, planSweepGrid(particles, probes.ids, p.hValues, KernelKind::M4), KernelKind::M4)),
        densities(buildDensityTable(particles, geometry.grid)),
        pressure(buildPressureTable(densities, eos)),
        curves(computeCurves(context(), PlummerModel(p.rc, p.mass), p.optimum.window)),
        optima(findOptima(context(), curves, p.optimum)) {}
  SweepContext context() const { return {particles, geometry, densities, pressure, eos}; }

  Polytrope eos;
  ParticleSet particles;
  ProbeSet probes;
  SweepGeometry geometry;
  DensityTable densities;
  PressureTable pressure;
  std::vector<ProbeCurves> curves;
  std::vector<ProbeOptima> optima;
};

// The size of eq. (3)'s terms at a probe and h, and what rounding allows their sum to differ by.
struct Terms {
  double sum = 0.0;  // Σ_j |t_j|, t_j = m_j (A_i + A_j) ∂W/∂r(r_ij, h) (x_i − x_j)/r
  // Σ_j |t_j| (kRound ε + |γ−2| (δ_i + δ_j)) + ε Σ_j ‖S_j‖₁, δ the gap between the ln ρ tables, S_j the
  // partial sums in the sweep's order (nearest first)
  double allowance = 0.0;
};

// The full computation at M and K beside the study's own density table at M = 1.
struct Reference {
  const FullComputation& f;
  const DensityTable& unit;
  double lnM;

  // |ln ρ_j| of the study at h_k, shifted by ln M, against the full computation's; and the same for the
  // slopes d ln ρ/d ln h (which the interpolation between grid values uses).
  double lnRhoGap(std::size_t k, ParticleId j) const {
    return std::abs(unit.lnRhoAt(k, j) + lnM - f.densities.lnRhoAt(k, j));
  }
  double slopeGap(std::size_t k, ParticleId j) const { return std::abs(unit.slopeAt(k, j) - f.densities.slopeAt(k, j)); }

  // From the full computation's tables: on the grid A at h itself, between grid values the larger of the
  // two nodes around h, with the slopes' gap over the cell (Hermite interpolation in ln h).
  Terms at(std::size_t p, double h) const {
    const HGrid& g = f.geometry.grid;
    std::size_t k = g.cellOf(h);
    if (k == HGrid::npos) k = g.size() - 1;
    const std::size_t k1 = g.h(k) == h ? k : std::min(k + 1, g.size() - 1);
    const double cell = std::log(g.h(k1) / g.h(k));
    const auto A = [&](ParticleId j) { return std::max(f.pressure.at(k, j), f.pressure.at(k1, j)); };
    const auto gap = [&](ParticleId j) {
      return std::max(lnRhoGap(k, j), lnRhoGap(k1, j)) + cell * std::max(slopeGap(k, j), slopeGap(k1, j));
    };
    const ProbeNeighbourhood& nb = f.geometry.probes[p];
    const Eigen::VectorXd& m = f.particles.masses();
    const double e = std::abs(f.eos.gamma - 2.0), gi = gap(nb.id);
    Terms t;
    Vec3 partial = Vec3::Zero();
    for (std::size_t q = 0; q < nb.j.size() && nb.r[q] < 2.0 * h; ++q) {
      const ParticleId j = nb.j[q];
      const double w = (A(nb.id) + A(j)) * CubicSpline::evaluate(nb.r[q], h).dwdr;
      const double term = m[static_cast<Eigen::Index>(j)] * std::abs(w);
      partial += w * Vec3(nb.mux[q], nb.muy[q], nb.muz[q]);
      t.sum += term;
      t.allowance += term * (kRound * kEps + e * (gi + gap(j))) + kEps * partial.lpNorm<1>();
    }
    return t;
  }
};

bool sameOrBothNan(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// The largest differences seen.
struct Worst {
  double lnRho = 0.0;           // |Δ ln ρ| between the density tables
  double fieldTerms = 0.0;      // |Δa| / (ε Σ|terms|)
  double fieldAllowance = 0.0;  // |Δa| / Terms::allowance
  double fieldRel = 0.0;        // |Δa| / |a|
  double exact = 0.0;           // |Δe| / (ε |e|)
  double errors = 0.0;          // |ΔE| / what Δa and Δe allow it
  double optimumH = 0.0;        // |Δh| / h at the optima, crossings and h_mod
  double optimumE = 0.0;        // |ΔE| at the optima
};

// An error within `allowed` (NaN where both are undefined).
void expectError(double got, double want, double allowed, double& worst, const std::string& what) {
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << what;
    return;
  }
  worst = std::max(worst, std::abs(got - want) / allowed);
  EXPECT_LE(std::abs(got - want), allowed) << what << ": " << got << " vs " << want;
}

// With |Δa| ≤ da and |Δe| ≤ de: ΔE_r, ΔE_mod ≤ (da + de)(1 + E)/|e| and ΔE_dir, Δcos Θ ≤ 2(da/|a| + de/|e|),
// each plus a few ε of its own arithmetic.
void expectErrors(const ErrorTerms& got, const ErrorTerms& want, const Vec3& e, const Vec3& a, double da,
                  double& worst, const std::string& what) {
  EXPECT_EQ(got.flags, want.flags) << what;
  const double ne = e.norm(), na = a.norm(), de = kExactUlps * kEps * ne;
  if (!(ne > 0.0)) return;  // the centre: nothing is defined
  expectError(got.eR, want.eR, (da + de) * (1.0 + want.eR) / ne + 8.0 * kEps, worst, what + " E_r");
  expectError(got.eMod, want.eMod, (da + de) * (1.0 + want.eMod) / ne + 8.0 * kEps, worst, what + " E_mod");
  if (!(na > 0.0)) return;
  expectError(got.eDir, want.eDir, 2.0 * (da / na + de / ne) + 8.0 * kEps, worst, what + " E_dir");
  expectError(got.cosTheta, want.cosTheta, 2.0 * (da / na + de / ne) + 8.0 * kEps, worst, what + " cos");
}

void expectField(const Vec3& got, const Vec3& want, const Terms& t, Worst& w, const std::string& what) {
  const double d = (got - want).norm();
  if (t.sum == 0.0) {
    EXPECT_EQ(d, 0.0) << what;
    return;
  }
  w.fieldTerms = std::max(w.fieldTerms, d / (kEps * t.sum));
  w.fieldAllowance = std::max(w.fieldAllowance, d / t.allowance);
  if (want.norm() > 0.0) w.fieldRel = std::max(w.fieldRel, d / want.norm());
  EXPECT_LE(d, t.allowance) << what;
}

void expectCurvesMatch(const std::vector<ProbeCurves>& got, const Reference& ref, Worst& w, const std::string& what) {
  const FullComputation& f = ref.f;
  ASSERT_EQ(got.size(), f.curves.size()) << what;
  const HGrid& g = f.geometry.grid;
  for (std::size_t p = 0; p < got.size(); ++p) {
    const ProbeCurves &a = got[p], &b = f.curves[p];
    const std::string at = what + ", probe " + std::to_string(p);
    const double ne = b.exact.norm();
    w.exact = std::max(w.exact, ne > 0.0 ? (a.exact - b.exact).norm() / (kEps * ne) : 0.0);
    EXPECT_LE((a.exact - b.exact).norm(), kExactUlps * kEps * ne) << at;
    // The tail bound's decisions compare ratios of sums of positive terms: the same grid value proves it.
    ASSERT_EQ(a.curve.computed, b.curve.computed) << at;
    EXPECT_EQ(a.curve.proven, b.curve.proven) << at;
    // A sum of positive terms with A in it: its relative rounding is that of A.
    const double tail = kRound * kEps + 2.0 * std::abs(f.eos.gamma - 2.0) * 2.0 * kDensityAccuracy;
    EXPECT_NEAR(a.curve.tailBound, b.curve.tailBound, tail * b.curve.tailBound) << at;
    for (std::size_t k = 0; k < b.curve.computed; ++k) {
      const std::string atk = at + ", h_" + std::to_string(k);
      EXPECT_EQ(a.curve.nNgb[k], b.curve.nNgb[k]) << atk;
      const Terms terms = ref.at(p, g.h(k));
      expectField(a.curve.field[k], b.curve.field[k], terms, w, atk);
      const ErrorTerms ta{a.curve.eR[k], a.curve.eMod[k], a.curve.eDir[k], a.curve.cosTheta[k], a.curve.flags[k]};
      const ErrorTerms tb{b.curve.eR[k], b.curve.eMod[k], b.curve.eDir[k], b.curve.cosTheta[k], b.curve.flags[k]};
      expectErrors(ta, tb, b.exact, b.curve.field[k], terms.allowance, w.errors, atk);
    }
  }
}

void expectOptimum(const Optimum& a, const Optimum& b, Worst& w, const std::string& what) {
  if (std::isnan(b.h)) {
    EXPECT_TRUE(std::isnan(a.h)) << what;
    return;
  }
  w.optimumH = std::max(w.optimumH, std::abs(a.h - b.h) / b.h);
  EXPECT_NEAR(a.h, b.h, kSearch * b.h) << what;
  EXPECT_EQ(a.nNgb, b.nNgb) << what;
  EXPECT_EQ(a.flags, b.flags) << what;
  for (const auto& [x, y] : {std::pair{a.errors.eR, b.errors.eR}, {a.errors.eMod, b.errors.eMod},
                             {a.errors.eDir, b.errors.eDir}}) {
    if (std::isnan(y)) continue;
    w.optimumE = std::max(w.optimumE, std::abs(x - y));
    EXPECT_NEAR(x, y, kSearch) << what;
  }
}

void expectOptimaMatch(const std::vector<ProbeOptima>& got, const FullComputation& f, Worst& w, const std::string& what) {
  ASSERT_EQ(got.size(), f.optima.size()) << what;
  for (std::size_t p = 0; p < got.size(); ++p) {
    const ProbeOptima &a = got[p], &b = f.optima[p];
    const std::string at = what + ", probe " + std::to_string(p);
    expectOptimum(a.byEr, b.byEr, w, at + " byEr");
    expectOptimum(a.byEmod, b.byEmod, w, at + " byEmod");
    expectOptimum(a.globalEr, b.globalEr, w, at + " globalEr");
    expectOptimum(a.globalEmod, b.globalEmod, w, at + " globalEmod");
    ASSERT_EQ(a.crossings.size(), b.crossings.size()) << at;
    for (std::size_t c = 0; c < a.crossings.size(); ++c) {
      w.optimumH = std::max(w.optimumH, std::abs(a.crossings[c].h - b.crossings[c].h) / b.crossings[c].h);
      EXPECT_NEAR(a.crossings[c].h, b.crossings[c].h, kSearch * b.crossings[c].h) << at;
    }
  }
}

// The double kernel at the h the study chose (h_mod is an optimum: to the search's resolution) against the
// full computation's eq. (3) at those same h: |a_mod| a_dir/|a_dir| moves by at most
// |Δa_mod| + 2|a_mod| |Δa_dir|/|a_dir|.
void expectDoubleKernelMatches(const std::vector<DoubleKernelEstimate>& got, const Reference& ref, double ratio,
                               Worst& w, const std::string& what) {
  const FullComputation& f = ref.f;
  ASSERT_EQ(got.size(), f.curves.size()) << what;
  for (std::size_t p = 0; p < got.size(); ++p) {
    const DoubleKernelEstimate& d = got[p];
    const std::string at = what + ", double kernel of probe " + std::to_string(p);
    const double want = f.optima[p].byEmod.h;
    if (std::isnan(want)) continue;
    w.optimumH = std::max(w.optimumH, std::abs(d.hMod - want) / want);
    EXPECT_NEAR(d.hMod, want, kSearch * want) << at;
    EXPECT_EQ(d.hDir, ratio * d.hMod) << at;
    const DoubleKernelEstimate r = doubleKernelAt(f.context(), p, f.curves[p].exact, d.hMod, d.hDir);
    const Vec3 mod = sweepFieldAt(f.context(), p, d.hMod), dir = sweepFieldAt(f.context(), p, d.hDir);
    if (!(dir.norm() > 0.0)) continue;
    const Terms tm = ref.at(p, d.hMod), td = ref.at(p, d.hDir);
    const double k = 2.0 * mod.norm() / dir.norm();
    const Terms terms{tm.sum + k * td.sum, tm.allowance + k * td.allowance};
    expectField(d.field, r.field, terms, w, at);
    expectErrors(d.errors, r.errors, f.curves[p].exact, r.field, terms.allowance, w.errors, at);
    EXPECT_EQ(d.nNgbMod, r.nNgbMod) << at;
    EXPECT_EQ(d.nNgbDir, r.nNgbDir) << at;
  }
}

void report(const Worst& w) {
  std::printf("worst over M, K, gamma: ln rho %.3g (%.3g eps), field %.3g eps*sum|terms| (%.3g of the allowance, %.3g relative), exact %.3g "
              "eps|e|, errors %.3g of their allowance, optimum h %.3g relative, E at optima %.3g\n",
              w.lnRho, w.lnRho / kEps, w.fieldTerms, w.fieldAllowance, w.fieldRel, w.exact, w.errors, w.optimumH, w.optimumE);
  for (const auto& [name, v] : {std::pair{"worst_ln_rho", w.lnRho}, {"worst_field_eps_terms", w.fieldTerms}, {"worst_field_of_allowance", w.fieldAllowance},
                                {"worst_field_relative", w.fieldRel},
                                {"worst_exact_eps", w.exact}, {"worst_errors_eps", w.errors},
                                {"worst_optimum_h_relative", w.optimumH}, {"worst_optimum_E", w.optimumE}})
    ::testing::Test::RecordProperty(name, std::to_string(v));
}

// Moving M and K (apart and together) reruns nothing: not the sample, the probes, the grid, the neighbour
// search, the densities, the pressure table, the curves, the optima or the double kernel; nothing is
// pending; the particles keep their positions (shared) and carry masses M/N.
TEST(StudyRescaling, MassAndKRerunNoStage) {
  for (const double gamma : kGammas) {
    Study s(unitStudy(gamma));
    (void)s.doubleKernel();
    const double* positions = s.particles().positions().data();
    for (const Normalisation& m : kMoves) {
      const StudyParams p = moved(unitStudy(gamma), m);
      const StageCounts before = s.counts();
      s.setParams(p);
      const SweepCost pending = s.pendingCost();
      EXPECT_EQ(pending.seconds(), 0.0) << describe(p);
      EXPECT_EQ(pending.peakBytes, 0U) << describe(p);
      (void)s.curves();
      (void)s.optima();
      (void)s.doubleKernel();
      (void)s.fieldAt(0, s.geometry().grid.h(40));
      const StageCounts c = s.counts();
      for (const auto& [a, b] : {std::pair{before.particles, c.particles}, {before.probes, c.probes},
                                 {before.grid, c.grid}, {before.geometry, c.geometry}, {before.densities, c.densities},
                                 {before.pressure, c.pressure}, {before.curves, c.curves}, {before.optima, c.optima},
                                 {before.doubleKernel, c.doubleKernel}})
        EXPECT_EQ(a, b) << describe(p);
      const ParticleSet& ps = s.particles();
      EXPECT_EQ(ps.positions().data(), positions) << describe(p);
      for (Eigen::Index j = 0; j < ps.masses().size(); ++j)
        ASSERT_EQ(ps.masses()[j], m.mass / static_cast<double>(p.n)) << describe(p);
      EXPECT_EQ(&s.curves(), &s.curves()) << "the rescaled copy is kept";
    }
  }
}

// The rescaled curves, fields between grid values, optima and double kernel equal the full computation
// at M and K: the curves to rounding, the optima to what the search resolves.
TEST(StudyRescaling, ResultsEqualAFullComputationAtMAndK) {
  Worst w;
  for (const double gamma : kGammas) {
    Study s(unitStudy(gamma));
    (void)s.doubleKernel();
    for (const Normalisation& m : kMoves) {
      const StudyParams p = moved(unitStudy(gamma), m);
      s.setParams(p);
      const FullComputation f(p);
      const Reference ref{f, s.densities(), std::log(m.mass)};
      ASSERT_EQ(s.probes().ids, f.probes.ids);
      const HGrid& g = s.geometry().grid;
      ASSERT_EQ(g.size(), f.geometry.grid.size());
      for (std::size_t k = 0; k < g.size(); ++k) ASSERT_EQ(g.h(k), f.geometry.grid.h(k));
      // The study's densities are those of unit mass: ρ scales by M, to the density stage's accuracy.
      for (std::size_t k = 0; k < g.size(); ++k)
        for (ParticleId j = 0; j < p.n; ++j) w.lnRho = std::max(w.lnRho, ref.lnRhoGap(k, j));
      EXPECT_LE(w.lnRho, 2.0 * kDensityAccuracy) << describe(p);
      expectCurvesMatch(s.curves(), ref, w, describe(p));
      for (std::size_t k = 3; k + 1 < g.size(); k += 17) {
        const double h = g.h(k) * std::pow(2.0, 0.37 / g.perOctave());
        for (std::size_t q = 0; q < f.curves.size(); ++q)
          expectField(s.fieldAt(q, h), sweepFieldAt(f.context(), q, h), ref.at(q, h), w,
                      describe(p) + ", field at h between grid values");
      }
      expectOptimaMatch(s.optima(), f, w, describe(p));
      expectDoubleKernelMatches(s.doubleKernel(), ref, p.ratio, w, describe(p));
    }
  }
  report(w);
}

// At M = 1, K = 1 the study hands out its stages themselves, bit for bit what the free functions give
// (every earlier result is unchanged), and it does so again after M and K have moved and come back.
TEST(StudyRescaling, TheUnitNormalisationIsTheStagesOwnBits) {
  const StudyParams p = unitStudy(5.0 / 3.0);
  Study s(p);
  const FullComputation f(p);
  const std::vector<ProbeCurves>* unit = &s.curves();
  ASSERT_EQ(unit->size(), f.curves.size());
  for (std::size_t q = 0; q < unit->size(); ++q) {
    const ErrorCurve &a = (*unit)[q].curve, &b = f.curves[q].curve;
    EXPECT_EQ((*unit)[q].exact, f.curves[q].exact);
    ASSERT_EQ(a.computed, b.computed);
    EXPECT_EQ(a.field, b.field);
    for (std::size_t k = 0; k < a.computed; ++k) EXPECT_TRUE(sameOrBothNan(a.eR[k], b.eR[k]));
    EXPECT_TRUE(sameOrBothNan(s.optima()[q].byEr.h, f.optima[q].byEr.h));
    EXPECT_TRUE(sameOrBothNan(s.optima()[q].byEmod.h, f.optima[q].byEmod.h));
  }
  s.setParams(moved(p, {3.7, 0.42}));
  EXPECT_NE(&s.curves(), unit);
  s.setParams(p);
  EXPECT_EQ(&s.curves(), unit);
  EXPECT_EQ(s.counts().curves, 1);
}

// A user's exact field need not scale: a change of M or K reruns the curves (and what follows), with the
// actual (γ, K) passed to it, but neither the sample, the search, the densities nor the pressure table.
// Against the same field as Plummer's built-in one it gives the built-in study's results, and the curves
// keep the user's own vectors.
TEST(StudyRescaling, AUserExactFieldIsCalledWithTheActualK) {
  const StudyParams p = unitStudy(1.4);
  Study mine(p), plummer(p);
  std::vector<Polytrope> seen;
  double modelMass = p.mass;
  std::vector<Vec3> given;
  mine.setExactField([&](const Positions& at, const Polytrope& eos) {
    seen.push_back(eos);
    given.clear();
    for (Eigen::Index c = 0; c < at.cols(); ++c)
      given.push_back(exactPressureField(PlummerModel(p.rc, modelMass), eos, at.col(c)));
    return given;
  });
  (void)mine.doubleKernel();
  const StageCounts before = mine.counts();
  const Normalisation m{3.7, 0.42};
  modelMass = m.mass;
  mine.setParams(moved(p, m));
  plummer.setParams(moved(p, m));
  (void)mine.doubleKernel();
  ASSERT_EQ(seen.size(), 2U);
  EXPECT_EQ(seen[1].gamma, p.gamma);
  EXPECT_EQ(seen[1].K, m.K);
  const StageCounts c = mine.counts();
  EXPECT_EQ(c.particles, before.particles);
  EXPECT_EQ(c.geometry, before.geometry);
  EXPECT_EQ(c.densities, before.densities);
  EXPECT_EQ(c.pressure, before.pressure);
  EXPECT_EQ(c.curves, before.curves + 1);
  EXPECT_EQ(c.optima, before.optima + 1);
  const std::vector<ProbeCurves>& a = mine.curves();
  const std::vector<ProbeCurves>& b = plummer.curves();
  ASSERT_EQ(a.size(), given.size());
  for (std::size_t q = 0; q < a.size(); ++q) {
    EXPECT_EQ(a[q].exact, given[q]);
    ASSERT_EQ(a[q].curve.computed, b[q].curve.computed);
    for (std::size_t k = 0; k < a[q].curve.computed; ++k) {
      EXPECT_EQ(a[q].curve.field[k], b[q].curve.field[k]);  // the same stage, the same factor
      // E(a, e/f) against E(f a, e): to rounding of the division by f
      const double ne = b[q].exact.norm();
      if (ne > 0.0) {
        EXPECT_NEAR(a[q].curve.eR[k], b[q].curve.eR[k],
                    16.0 * kEps * (1.0 + b[q].curve.eR[k] + b[q].curve.field[k].norm() / ne));
      }
    }
    EXPECT_TRUE(sameOrBothNan(mine.optima()[q].byEr.h, plummer.optima()[q].byEr.h) ||
                std::abs(mine.optima()[q].byEr.h - plummer.optima()[q].byEr.h) <= kSearch * plummer.optima()[q].byEr.h);
  }
  // Back to Plummer's field: a change of M alone is again a rescaling.
  mine.setExactField({});
  (void)mine.optima();
  const StageCounts d = mine.counts();
  mine.setParams(moved(p, {1.0, 0.42}));
  (void)mine.optima();
  EXPECT_EQ(mine.counts().curves, d.curves);
  EXPECT_EQ(mine.counts().optima, d.optima);
}

}  // namespace
}  // namespace sphx
