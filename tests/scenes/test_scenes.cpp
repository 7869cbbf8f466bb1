// Display-free tests of the scene layer: what each scene asks the workbench to compute (and nothing
// more), that the figures draw the numbers of the study, presets, and the image comparison.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <fstream>
#include <numbers>

#include "image.hpp"
#include "presets.hpp"
#include "scene.hpp"
#include "scene_common.hpp"
#include "scene_fixtures.hpp"
#include "sphx/estimators.hpp"
#include "sphx/sampler.hpp"

namespace sphx::scenes {
namespace {

TEST(SceneNeeds, OverlayComputesOnlyTheProbesAndNeverTheWholeField) {
  Workbench bench;
  const SceneParams p = small();
  run("overlay", p, bench);
  const WorkCounts c = bench.counts();
  EXPECT_EQ(c.wholeFieldRuns, 0);
  EXPECT_EQ(c.wholeFieldPairs, 0U);
  EXPECT_EQ(c.probeCurves, 3 * p.perShell);  // E(h) curves for the 3 × perShell probes only
  EXPECT_EQ(c.stages.particles, 1);
  EXPECT_EQ(c.stages.densities, 1);
  EXPECT_EQ(c.stages.optima, 1);
  EXPECT_EQ(c.stages.doubleKernel, 0);  // the E_r-optimal method needs no double kernel
}

TEST(SceneNeeds, EveryGammaOfTheProfileReusesTheSampleTreeAndDensities) {
  Workbench bench;
  SceneParams p = small();
  p.gammas = {7.0 / 5.0, 5.0 / 3.0, 2.0};
  run("min-error-profile", p, bench);
  const WorkCounts c = bench.counts();
  EXPECT_EQ(c.stages.particles, 1);
  EXPECT_EQ(c.stages.geometry, 1);
  EXPECT_EQ(c.stages.densities, 1);
  EXPECT_EQ(c.stages.pressure, 3);
  EXPECT_EQ(c.stages.optima, 3);
  EXPECT_EQ(c.wholeFieldRuns, 0);
}

TEST(SceneNeeds, ChangingOnlyTheKernelRatioRedoesOnlyTheDoubleKernel) {
  Workbench bench;
  SceneParams p = small();
  p.method = Method::DoubleKernel;
  run("overlay", p, bench);
  const WorkCounts before = bench.counts();
  p.ratio = std::cbrt(2.0);
  run("overlay", p, bench);
  const WorkCounts after = bench.counts();
  EXPECT_EQ(after.stages.densities, before.stages.densities);
  EXPECT_EQ(after.stages.optima, before.stages.optima);
  EXPECT_EQ(after.stages.doubleKernel, before.stages.doubleKernel + 1);
}

// A new kernel keeps the sample, the probes and their sorted neighbourhoods (the workbench's study of the
// new kernel shares them with the first's), recomputes the densities and what follows, and the numbers
// shown change.
TEST(SceneNeeds, ChangingOnlyTheKernelKeepsTheSampleAndRedoesTheDensities) {
  Workbench bench;
  SceneParams p = small();
  const Rendered m4 = run("overlay", p, bench);
  const WorkCounts before = bench.counts();
  p.kernel = KernelKind::WendlandC6;
  const Rendered c6 = run("overlay", p, bench);
  const WorkCounts after = bench.counts();
  EXPECT_EQ(after.stages.particles, before.stages.particles);
  EXPECT_EQ(after.stages.probes, before.stages.probes);
  EXPECT_EQ(after.stages.neighbourhoods, before.stages.neighbourhoods);  // no neighbourhood sorted again
  EXPECT_EQ(after.stages.densities, before.stages.densities + 1);
  EXPECT_EQ(after.stages.optima, before.stages.optima + 1);
  ASSERT_EQ(c6.probes.size(), m4.probes.size());
  int moved = 0;
  for (std::size_t i = 0; i < m4.probes.size(); ++i) {
    EXPECT_EQ(c6.probes[i].id, m4.probes[i].id);
    moved += c6.probes[i].hOptEr != m4.probes[i].hOptEr;
  }
  EXPECT_GT(moved, 0) << "the E_r optima did not move with the kernel";
  // Back to M4: the same numbers as at first (M4's own study, not a stale copy of C6's).
  p.kernel = KernelKind::M4;
  const Rendered again = run("overlay", p, bench);
  EXPECT_EQ(bench.counts().stages.particles, before.stages.particles);
  for (std::size_t i = 0; i < m4.probes.size(); ++i) EXPECT_EQ(again.probes[i].hOptEr, m4.probes[i].hOptEr);
}

TEST(SceneNeeds, ErrorVsTimeRunsEachWholeFieldMethodOncePerRepeat) {
  Workbench bench;
  SceneParams p = small();
  p.repeat = 2;
  p.costInPairs = false;
  const Rendered r = run("error-vs-time", p, bench);
  // 6 single-kernel fractions, 4 + 4 double-kernel h_mod, 5 values of η, each timed `repeat` times.
  EXPECT_EQ(bench.counts().wholeFieldRuns, 19 * p.repeat);
  EXPECT_EQ(r.table.values.size(), 20U);  // and the oracle
  // The η rows name their η and no neighbour fraction; the figure says how far time and pairs agree.
  std::size_t etaRows = 0;
  for (std::size_t i = 0; i < r.table.values.size(); ++i)
    if (r.table.text[i][0] == "eta") {
      ++etaRows;
      EXPECT_TRUE(std::isnan(r.table.values[i][0]));
      EXPECT_GT(r.table.values[i][1], 0.9);
    }
  EXPECT_EQ(etaRows, 5U);
  EXPECT_NE(r.figure.footnote.find("run time per kernel pair"), std::string::npos);
}

TEST(SceneNeeds, ErrorVsTimePairCountsFollowTheNeighbourDefinition) {
  // A single kernel at a fixed count visits exactly N_n = count others per particle: N·count pairs.
  Workbench bench;
  SceneParams p = small();
  const Rendered r = run("error-vs-time", p, bench);
  const double count = std::round(0.01 * static_cast<double>(p.n));  // the 1 % row
  const auto& row = r.table.values.front();
  EXPECT_EQ(row[0], 1.0);
  EXPECT_EQ(row[5], count * static_cast<double>(p.n));  // columns: percent, eta, ratio, median, min, pairs
}

// The overlay draws, for every probe, the exact vector straight down with length ∝ |e| and the SPH
// vector turned clockwise by Θ with length ∝ |a|; check the drawing against the study's numbers.
// h/h_opt = t acts in every method (issue 15): each probe's estimate is eq. (3) at t times the method's
// own h, held to sphPressureField at that uniform h (the neighbour-list path, not the sweep's table).
TEST(SceneNeeds, HOverHoptMovesTheEstimateInEveryMethod) {
  for (const Method m : {Method::ErOptimal, Method::FixedCount, Method::EtaRule}) {
    Workbench bench;
    SceneParams p = small();
    p.method = m;
    p.ratio = 1.0;  // single kernel for the rules
    const Rendered base = run("overlay", p, bench);
    const WorkCounts before = bench.counts();
    EXPECT_DOUBLE_EQ(hOverHopt(p), 1.0);
    setHOverHopt(p, 1.5);
    EXPECT_EQ(p.hRatio, 1.5);
    const Rendered moved = run("overlay", p, bench);
    const WorkCounts after = bench.counts();
    // Nothing upstream reruns; the rules redo only their 90-probe double-kernel stage.
    EXPECT_EQ(after.stages.densities, before.stages.densities);
    EXPECT_EQ(after.stages.curves, before.stages.curves);
    EXPECT_EQ(after.stages.optima, before.stages.optima);
    EXPECT_EQ(after.stages.doubleKernel, before.stages.doubleKernel + (m == Method::ErOptimal ? 0 : 1));
    const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(p.rc), p.n, p.seed));
    ASSERT_EQ(moved.table.values.size(), base.table.values.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < moved.table.values.size(); ++i) {
      const std::vector<double>& a = base.table.values[i];
      const std::vector<double>& b = moved.table.values[i];
      ASSERT_EQ(a[1], b[1]);           // the same probe
      EXPECT_EQ(b[3], 1.5 * a[3]);     // h = t · the method's h
      const auto id = static_cast<ParticleId>(b[1]);
      const FieldEstimate f = sphPressureField(ps, Polytrope{p.gamma}, UniformH{b[3]}, IdList{id});
      const Vec3 x = ps.positions().col(id);
      const ErrorTerms t = decomposeError(exactPressureField(PlummerModel(p.rc), Polytrope{p.gamma}, x), f.field.col(0));
      EXPECT_EQ(b[4], static_cast<double>(f.neighbours[0]));
      worst = std::max(worst, std::abs(b[8] - t.eR));
    }
    // Between grid values P/ρ² is Hermite-interpolated: the field within 1e-6 of Σ|terms|, which at the η
    // rule's few neighbours can be several |e| (2.4e-6 seen); a wrong h would move E_r by ~0.1.
    EXPECT_LT(worst, 1e-5) << methodName(m);
    EXPECT_NE(moved.figure.panels[0].series[1].name, base.figure.panels[0].series[1].name);
  }
}

// r_c is an exact rescaling (issue 15): moving it reruns no stage, and the figure's numbers equal a
// full recomputation at the new r_c (a new sample, search, sweep and optimum search) to rounding.
TEST(SceneNeeds, RcIsARescalingThatRerunsNothing) {
  for (const Method m : {Method::ErOptimal, Method::DoubleKernel, Method::FixedCount}) {
    Workbench bench;
    SceneParams p = small();
    p.method = m;
    run("overlay", p, bench);
    const WorkCounts before = bench.counts();
    p.rc = 0.8;
    const Rendered moved = run("overlay", p, bench);
    const WorkCounts after = bench.counts();
    for (const auto& [a, b] : {std::pair{before.stages.particles, after.stages.particles},
                               {before.stages.geometry, after.stages.geometry},
                               {before.stages.densities, after.stages.densities},
                               {before.stages.pressure, after.stages.pressure},
                               {before.stages.curves, after.stages.curves},
                               {before.stages.optima, after.stages.optima},
                               {before.stages.doubleKernel, after.stages.doubleKernel}})
      EXPECT_EQ(a, b) << methodName(m);
    Workbench fresh;
    const Rendered full = run("overlay", p, fresh);
    // The curves on the grid are functions of the sample alone: equal to rounding.
    const Needs needs = makeScene("overlay")->needs(p);
    const Results rescaled = bench.fulfil(needs), recomputed = fresh.fulfil(needs);
    const StudyResult &a = rescaled.studies.front(), &b = recomputed.studies.front();
    ASSERT_EQ(a.curves.size(), b.curves.size());
    double worstCurve = 0.0;
    for (std::size_t q = 0; q < a.curves.size(); ++q) {
      const ErrorCurve &ca = a.curves[q].curve, &cb = b.curves[q].curve;
      EXPECT_LT((a.curves[q].exact - b.curves[q].exact).norm(), 1e-14 * b.curves[q].exact.norm() + 1e-300);
      for (std::size_t k = 0; k < std::min(ca.computed, cb.computed); ++k) {
        EXPECT_EQ(ca.nNgb[k], cb.nNgb[k]);
        EXPECT_NEAR(a.h[k], b.h[k], 4e-16 * b.h[k]);
        worstCurve = std::max({worstCurve, std::abs(ca.eR[k] - cb.eR[k]), (ca.field[k] - cb.field[k]).norm() / cb.field[k].norm()});
      }
    }
    EXPECT_LT(worstCurve, 1e-12) << methodName(m);
    // The figure's numbers at each method's h: that h is found by Brent's method to 1e-6 relative, so the
    // two runs agree to what the search resolves, not to rounding.
    ASSERT_EQ(full.table.values.size(), moved.table.values.size());
    double worstRel = 0.0, worstErr = 0.0;
    for (std::size_t i = 0; i < full.table.values.size(); ++i) {
      const std::vector<double>& x = moved.table.values[i];
      const std::vector<double>& y = full.table.values[i];
      ASSERT_EQ(x[1], y[1]);  // the same probe
      EXPECT_EQ(x[4], y[4]);  // N_n
      for (const std::size_t c : {2U, 3U, 5U, 6U}) worstRel = std::max(worstRel, std::abs(x[c] - y[c]) / std::abs(y[c]));
      for (const std::size_t c : {7U, 8U, 9U, 10U, 11U}) worstErr = std::max(worstErr, std::abs(x[c] - y[c]));
    }
    EXPECT_LT(worstRel, 1e-6) << methodName(m);
    EXPECT_LT(worstErr, 1e-6) << methodName(m);
    EXPECT_EQ(moved.figure.panels.size(), full.figure.panels.size());
  }
}

TEST(SceneNeeds, HOverHoptIsTheKernelRatioForTheDoubleKernel) {
  SceneParams p = small();
  p.method = Method::DoubleKernel;
  setHOverHopt(p, 1.25);
  EXPECT_EQ(p.ratio, 1.25);
  EXPECT_EQ(p.hRatio, 1.0);
  EXPECT_EQ(hOverHoptLabel(Method::DoubleKernel), "k = h_dir/h_mod");
  EXPECT_EQ(hOverHoptLabel(Method::ErOptimal), "h/h_opt");
}

TEST(Overlay, ArrowsHaveTheModuliAndTheClockwiseAngleOfTheEstimate) {
  Workbench bench;
  const SceneParams p = small();
  const Rendered r = run("overlay", p, bench);
  // Recompute the expected vectors independently: the SPH field at the E_r-optimal h of each probe.
  Study study(shellStudy(p));  // the E_r-optimal method's study, built from the same parameters
  const auto& curves = study.curves();
  const auto& optima = study.optima();
  ASSERT_EQ(r.figure.panels.size(), 3U);
  std::size_t checked = 0;
  for (std::size_t s = 0; s < 3; ++s) {
    const Series& exact = r.figure.panels[s].series[0];
    const Series& sph = r.figure.panels[s].series[1];
    ASSERT_EQ(exact.x.size(), 6 * p.perShell);  // shaft + two head strokes, 2 points each
    // Rows of the table for this shell, in drawing order.
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < r.table.values.size(); ++i)
      if (r.table.values[i][0] == static_cast<double>(s)) rows.push_back(i);
    ASSERT_EQ(rows.size(), p.perShell);
    double scale = 0.0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const auto id = static_cast<ParticleId>(r.table.values[rows[k]][1]);
      const auto& ids = study.probes().ids;
      const std::size_t q = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), id) - ids.begin());
      const Vec3 e = curves[q].exact;
      const Vec3 a = study.fieldAt(q, optima[q].byEr.h);
      const double ex = exact.x[6 * k + 1] - exact.x[6 * k], ey = exact.y[6 * k + 1] - exact.y[6 * k];
      const double ax = sph.x[6 * k + 1] - sph.x[6 * k], ay = sph.y[6 * k + 1] - sph.y[6 * k];
      EXPECT_EQ(ex, 0.0);
      EXPECT_LT(ey, 0.0);  // toward the centre: down
      if (k == 0) scale = -ey / e.norm();
      EXPECT_NEAR(-ey, scale * e.norm(), 1e-9 * scale * e.norm());
      EXPECT_NEAR(std::hypot(ax, ay), scale * a.norm(), 1e-9 * scale * a.norm());
      // Clockwise from "down" by Θ: the x component is −|a| sin Θ, so it points left, never right.
      const double theta = std::acos(std::clamp(e.normalized().dot(a.normalized()), -1.0, 1.0));
      EXPECT_NEAR(std::atan2(-ax, -ay), theta, 1e-9);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * p.perShell);
}

TEST(Figures, EveryScenesFigureHasLabelledAxesALegendAndSomethingToDraw) {
  Workbench bench;
  for (const std::string& name : sceneNames()) {
    SCOPED_TRACE(name);
    const Rendered r = run(name, small(), bench);
    if (r.figure.scene3d) {  // the 3-D view: points, the exact and SPH arrows, and its numbers
      EXPECT_FALSE(r.figure.scene3d->points.xyz.empty()) << name;
      EXPECT_EQ(r.figure.scene3d->arrows.size(), 2U) << name;
      EXPECT_FALSE(r.table.values.empty()) << name;
      continue;
    }
    EXPECT_FALSE(r.figure.title.empty());
    EXPECT_FALSE(r.figure.footnote.empty());
    bool legend = false, xLabel = false, yLabel = false;
    for (const Panel& p : r.figure.panels) {
      legend = legend || p.legend;
      xLabel = xLabel || !p.x.label.empty();
      yLabel = yLabel || !p.y.label.empty() || !p.y.visible;
      std::size_t finite = 0;
      for (const Series& s : p.series)
        for (std::size_t i = 0; i < s.x.size(); ++i) finite += std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
      EXPECT_GT(finite, 0U) << p.title;
    }
    EXPECT_TRUE(legend);
    EXPECT_TRUE(xLabel);
    EXPECT_TRUE(yLabel);
    EXPECT_FALSE(r.table.values.empty());
  }
}

TEST(Figures, DirectionErrorAtTheModulusOptimumIsTheCurvesValueThere) {
  // Fig. 10 at h/h_opt = 1 must equal E_dir at the E_mod optimum of the sweep.
  Workbench bench;
  SceneParams p = small();
  p.rcs = {p.rc};
  const Rendered r = run("direction-vs-ratio", p, bench);
  Study study(shellStudy(p));  // the E_r-optimal method's study, built from the same parameters
  const auto& optima = study.optima();
  for (std::size_t s = 0; s < 3; ++s) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t q = 0; q < optima.size(); ++q)
      if (study.probes().shell[q] == static_cast<int>(s) && std::isfinite(optima[q].byEmod.errors.eDir)) {
        sum += optima[q].byEmod.errors.eDir;
        ++n;
      }
    bool found = false;
    for (const auto& row : r.table.values)
      if (row[1] == static_cast<double>(s) && row[2] == 1.0) {
        EXPECT_NEAR(row[3], sum / n, 1e-9);
        found = true;
      }
    EXPECT_TRUE(found);
  }
}

TEST(SceneParamsCheck, OutOfRangeValuesAreRefusedWithTheirName) {
  SceneParams p;
  p.gamma = -1.0;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = SceneParams{};
  p.ratio = 0.0;
  try {
    validate(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ratio"), std::string::npos);
  }
  EXPECT_THROW(makeScene("no-such-scene"), std::invalid_argument);
  EXPECT_THROW(parseMethod("best"), std::invalid_argument);
}

TEST(Presets, EveryPaperFigureHasAPresetThatLoads) {
  const auto names = presetNames();
  for (int i = 1; i <= 13; ++i) {
    const std::string n = "fig" + std::to_string(i);
    ASSERT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    const Preset p = loadPreset(n);
    EXPECT_EQ(p.params.n, 10000U) << n;
    EXPECT_FALSE(p.title.empty());
    EXPECT_NO_THROW(makeScene(p.scene));
  }
  EXPECT_EQ(loadPreset("fig3").params.rc, 0.25);
  EXPECT_EQ(loadPreset("fig4").params.rc, 0.5);
  EXPECT_EQ(loadPreset("fig9").params.rc, 0.5);
  EXPECT_EQ(loadPreset("fig3").params.gamma, 5.0 / 3.0);
}

TEST(Presets, RoundTripThroughJsonKeepsEveryParameter) {
  Preset p;
  p.scene = "double-kernel";
  p.title = "t";
  p.params.rc = 0.5;
  p.params.gamma = 7.0 / 5.0;
  p.params.ratio = std::cbrt(2.0);
  p.params.method = Method::FixedCount;
  p.params.neighbourPercent = 12.5;
  p.params.rcs = {0.25, 1.0};
  p.params.kernel = KernelKind::WendlandC4;
  const Preset q = parsePreset(toJson(p), "roundtrip");
  EXPECT_EQ(q.params.kernel, KernelKind::WendlandC4);
  EXPECT_EQ(q.scene, p.scene);
  EXPECT_EQ(q.params.rc, p.params.rc);
  EXPECT_EQ(q.params.gamma, p.params.gamma);
  EXPECT_EQ(q.params.ratio, p.params.ratio);
  EXPECT_EQ(q.params.method, p.params.method);
  EXPECT_EQ(q.params.neighbourPercent, p.params.neighbourPercent);
  EXPECT_EQ(q.params.rcs, p.params.rcs);
}

TEST(Presets, BadFilesAreRefusedWithAClearMessage) {
  auto message = [](const std::string& json) {
    try {
      (void)parsePreset(json, "bad.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message(R"({"params": {}})").find("missing 'scene'"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "nope"})").find("unknown scene"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "overlay", "params": {"gamma": "5/0"}})").find("'gamma'"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "overlay", "params": {"rc": -1}})").find("r_c"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "overlay", "params": {"colour": 1}})").find("unknown parameter"), std::string::npos);
  EXPECT_NE(message(R"({"scene": "overlay", "params": {"N": 2.5}})").find("whole number"), std::string::npos);
  EXPECT_EQ(parsePreset(R"({"scene": "overlay", "params": {"gamma": "7/5"}})", "x").params.gamma, 7.0 / 5.0);
  // An unknown kernel names the file and lists the kernels.
  const std::string k = message(R"({"scene": "overlay", "params": {"kernel": "gaussian"}})");
  EXPECT_NE(k.find("bad.json"), std::string::npos) << k;
  EXPECT_NE(k.find("unknown kernel 'gaussian'"), std::string::npos) << k;
  for (const KernelKind kind : kKernelKinds) EXPECT_NE(k.find(kernelName(kind)), std::string::npos) << k;
  EXPECT_NE(message(R"({"scene": "overlay", "params": {"kernel": 4}})").find("'kernel' must be a string"),
            std::string::npos);
}

// Every kernel by its name in a preset, and the default is the paper's M4 (a preset without the key).
TEST(Presets, EveryKernelIsReadByItsName) {
  EXPECT_EQ(loadPreset("fig3").params.kernel, KernelKind::M4);
  for (const KernelKind k : kKernelKinds) {
    const Preset p =
        parsePreset(R"({"scene": "overlay", "params": {"kernel": ")" + kernelName(k) + R"("}})", "k.json");
    EXPECT_EQ(p.params.kernel, k) << kernelName(k);
    EXPECT_NE(toJson(p).find(R"("kernel": ")" + kernelName(k) + '"'), std::string::npos) << toJson(p);
  }
}

// Each figure's footnote names its kernel: the paper's words for M4, the family and order for the others.
TEST(Figures, TheFootnoteNamesTheKernel) {
  const std::vector<std::pair<KernelKind, std::string>> words = {
      {KernelKind::M4, "cubic-spline kernel"},   {KernelKind::M5, "quartic-spline kernel M5"},
      {KernelKind::M6, "quintic-spline kernel M6"}, {KernelKind::WendlandC2, "Wendland C2 kernel"},
      {KernelKind::WendlandC4, "Wendland C4 kernel"}, {KernelKind::WendlandC6, "Wendland C6 kernel"}};
  for (const auto& [k, w] : words) {
    SceneParams p;
    p.kernel = k;
    EXPECT_NE(footnote(p, true).find(w), std::string::npos) << footnote(p, true);
    for (const auto& [other, ow] : words) {
      if (other == k) continue;
      EXPECT_EQ(footnote(p, false).find(ow), std::string::npos) << footnote(p, false);
    }
  }
  // And a figure made with a kernel says so.
  Workbench bench;
  SceneParams p = small();
  p.kernel = KernelKind::M6;
  for (const char* scene : {"overlay", "error-vs-h"}) {
    const Rendered r = run(scene, p, bench);
    EXPECT_NE(r.figure.footnote.find("quintic-spline kernel M6"), std::string::npos) << scene << ": " << r.figure.footnote;
  }
}

// The η rule has no h below η = (σ f(0))^(1/3): for the Wendland C6 kernel σ f(0) = 1365/(512π), η ≈ 0.947,
// well above M4's π^(−1/3) ≈ 0.683. Only the η rule asks (another method does not use η).
TEST(SceneParamsCheck, TheEtaRuleIsCheckedAgainstTheKernel) {
  const double lowest = std::cbrt(1365.0 / (512.0 * std::numbers::pi));
  SceneParams p;
  p.method = Method::EtaRule;
  p.kernel = KernelKind::WendlandC6;
  p.eta = 0.99 * lowest;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p.eta = 1.01 * lowest;
  EXPECT_NO_THROW(validate(p));
  p.eta = 0.99 * lowest;
  p.kernel = KernelKind::M4;
  EXPECT_NO_THROW(validate(p));
  p.kernel = KernelKind::WendlandC6;
  p.method = Method::FixedCount;
  EXPECT_NO_THROW(validate(p));
}

// A whole-field run of a scene computes with the kernel of its study.
// A kept study stays at the r_c it was made with and hands out its results rescaled; a whole-field run on
// its sample must be held to the exact field of that sample, not to the rescaled one. At r_c = 0.5 its
// probes' errors are those of a workbench that starts there (the sample is the r_c = 0.25 one doubled).
TEST(SceneNeeds, WholeFieldErrorsDoNotDependOnTheRcTheStudyWasMadeAt) {
  SceneParams p = small();
  Workbench moved, fresh;
  (void)run("overlay", p, moved);  // the study is made at r_c = 0.25
  p.rc = 0.5;
  const Needs needs = makeScene("error-vs-time")->needs(p);
  ASSERT_FALSE(needs.fields.empty());
  const Results a = moved.fulfil(needs), b = fresh.fulfil(needs);
  ASSERT_EQ(a.fields.size(), b.fields.size());
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    ASSERT_EQ(a.fields[i].probeErrors.size(), b.fields[i].probeErrors.size());
    for (std::size_t q = 0; q < a.fields[i].probeErrors.size(); ++q) {
      const double want = b.fields[i].probeErrors[q].eR;
      if (!std::isfinite(want)) continue;
      EXPECT_NEAR(a.fields[i].probeErrors[q].eR, want, 1e-9 * std::max(1.0, want)) << "run " << i << ", probe " << q;
    }
  }
}

TEST(SceneNeeds, WholeFieldRunsUseTheStudysKernel) {
  SceneParams p = small();
  p.kernel = KernelKind::M6;
  p.colouring = "density-error";
  Workbench bench;
  const Needs needs = makeScene("particles-3d")->needs(p);
  ASSERT_EQ(needs.fields.size(), 1U);
  const Results res = bench.fulfil(needs);
  const FieldResult& f = res.fields.front();
  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(p.rc), p.n, p.seed), 1.0);
  const auto count = static_cast<std::size_t>(std::llround(p.neighbourPercent / 100.0 * static_cast<double>(p.n)));
  const PlummerModel model(p.rc);
  for (const KernelKind k : {KernelKind::M6, KernelKind::M4}) {
    const FieldEstimate e = sphPressureField(ps, Polytrope{p.gamma}, FixedNeighbours{count}, allParticles(p.n), k);
    double worst = 0.0;
    for (std::size_t j = 0; j < p.n; j += 7) {
      const double want = std::abs(e.rho[j] / model.density(ps.positions().col(static_cast<Eigen::Index>(j)).norm()) - 1.0);
      worst = std::max(worst, std::abs(f.densityError[j] - want));
    }
    if (k == KernelKind::M6) {
      EXPECT_LT(worst, 1e-12) << "the run is M6's";
    } else {
      EXPECT_GT(worst, 1e-6) << "and not M4's";
    }
  }
}


TEST(ImageCompare, CountsOnlyPixelsBeyondTheTolerance) {
  Image a;
  a.width = 4;
  a.height = 3;
  a.rgb.assign(36, 100);
  Image b = a;
  EXPECT_EQ(compareImages(a, b, 0).differing, 0U);
  b.rgb[5] = 140;   // pixel 1, blue +40
  b.rgb[30] = 110;  // pixel 10, red +10
  const ImageDiff d = compareImages(a, b, 16);
  EXPECT_EQ(d.differing, 1U);
  EXPECT_EQ(d.maxChannelDiff, 40);
  EXPECT_EQ(d.diff.rgb[3], 255);  // pixel 1 marked red
  EXPECT_EQ(compareImages(a, b, 5).differing, 2U);
  Image c = a;
  c.width = 3;
  c.rgb.resize(27);
  EXPECT_FALSE(compareImages(a, c, 255).sameSize);
}

TEST(ImageCompare, PngRoundTripIsLossless) {
  Image a;
  a.width = 5;
  a.height = 2;
  for (int i = 0; i < 30; ++i) a.rgb.push_back(static_cast<std::uint8_t>(i * 8));
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "sphx_png_roundtrip.png";
  writePng(path, a);
  const Image b = readPng(path);
  std::filesystem::remove(path);
  EXPECT_EQ(b.width, 5);
  EXPECT_EQ(b.height, 2);
  EXPECT_EQ(b.rgb, a.rgb);
  EXPECT_THROW(readPng("/nonexistent.png"), std::runtime_error);
}

// particles-3d: the default colouring (r/r_c) runs no whole-field computation, the density-error and
// E_r colourings one each, and the arrows are the overlay's estimates for every method and h/h_opt.
TEST(Particles3d, WholeFieldOnlyForItsColouringsAndTheOverlaysArrows) {
  for (const Method m : {Method::ErOptimal, Method::FixedCount, Method::DoubleKernel, Method::EtaRule}) {
    SCOPED_TRACE(methodName(m));
    SceneParams p = small();
    p.method = m;
    p.hRatio = m == Method::DoubleKernel ? 1.0 : 1.3;
    Workbench bench;
    const Rendered r = run("particles-3d", p, bench);
    EXPECT_EQ(bench.counts().wholeFieldRuns, 0);
    ASSERT_TRUE(r.figure.scene3d.has_value());
    const Scene3D& s3 = *r.figure.scene3d;
    EXPECT_GT(s3.points.xyz.size(), 3 * p.n / 2);          // most of the sample lies inside r = 3 r_c
    EXPECT_EQ(3 * s3.points.scalar.size(), s3.points.xyz.size());  // coloured by r/r_c
    ASSERT_TRUE(s3.scale.has_value());
    EXPECT_EQ(s3.spheres.size(), 3U);
    ASSERT_EQ(s3.arrows.size(), 2U);
    ASSERT_EQ(s3.arrows[1].vector.size(), 3 * 3 * p.perShell);
    ASSERT_EQ(r.probes.size(), 3 * p.perShell);
    ASSERT_EQ(r.anchors.size(), r.probes.size());

    const Rendered o = run("overlay", p, bench);
    EXPECT_EQ(bench.counts().wholeFieldRuns, 0);
    ASSERT_EQ(o.probes.size(), r.probes.size());
    const Results res = bench.fulfil(Needs{{methodNeed(p)}, {}, 1, false});
    const StudyResult& st = res.studies.front();
    std::vector<std::size_t> order;
    for (std::size_t sh = 0; sh < 3; ++sh)
      for (const std::size_t q : shellByRadius(st, sh)) order.push_back(q);
    ASSERT_EQ(order.size(), r.probes.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      const Vec3 a = methodEstimate(p, st, order[i]).field, e = st.curves[order[i]].exact;
      EXPECT_EQ(r.probes[i].id, o.probes[i].id);
      EXPECT_EQ(r.probes[i].h, o.probes[i].h);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(s3.arrows[1].vector[3 * i + static_cast<std::size_t>(k)], a[k]);
        EXPECT_EQ(s3.arrows[0].vector[3 * i + static_cast<std::size_t>(k)], e[k]);
      }
      EXPECT_DOUBLE_EQ(o.table.values[i][6], a.norm());  // the overlay's sph_modulus column
    }
  }

  SceneParams p = small();
  Workbench bench;
  p.colouring = "density-error";
  const Rendered d = run("particles-3d", p, bench);
  EXPECT_EQ(bench.counts().wholeFieldRuns, 1);
  ASSERT_TRUE(d.figure.scene3d.has_value());
  const Scene3D& s3 = *d.figure.scene3d;
  ASSERT_EQ(3 * s3.points.scalar.size(), s3.points.xyz.size());
  ASSERT_TRUE(s3.scale.has_value() && s3.scale->log);
  std::vector<double> err;
  for (const double v : s3.points.scalar) {
    EXPECT_TRUE(std::isfinite(v) && v >= 0.0);
    err.push_back(v);
  }
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.5);  // a 10 % neighbour count gets most densities within 50 %
  p.colouring = "er";
  (void)run("particles-3d", p, bench);
  EXPECT_EQ(bench.counts().wholeFieldRuns, 2);
  p.colouring = "grey";
  const Rendered g = run("particles-3d", p, bench);
  EXPECT_EQ(bench.counts().wholeFieldRuns, 2);
  EXPECT_TRUE(g.figure.scene3d->points.scalar.empty());
  p.colouring = "pink";
  EXPECT_THROW(run("particles-3d", p, bench), std::invalid_argument);
}

}  // namespace
}  // namespace sphx::scenes
