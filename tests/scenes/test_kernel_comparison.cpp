// The kernel-comparison scene (issue 14): six kernels on one sample and one sort of the probes'
// neighbourhoods, each kernel's numbers equal to its own study's, a return recomputing nothing, and the
// panel that follows the probe under the mouse.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "scene.hpp"
#include "scene_common.hpp"
#include "scene_fixtures.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"

namespace sphx::scenes {
namespace {

// Every stage alike but the geometry, which counts `recounts` more: N_n recounted on a study's grid as
// the sorted neighbourhoods come back to it from the kernel that used them last.
void expectSameStages(const StageCounts& a, const StageCounts& b, int recounts) {
  EXPECT_EQ(a.particles, b.particles);
  EXPECT_EQ(a.probes, b.probes);
  EXPECT_EQ(a.grid, b.grid);
  EXPECT_EQ(a.neighbourhoods, b.neighbourhoods);
  EXPECT_EQ(a.geometry, b.geometry + recounts);
  EXPECT_EQ(a.densities, b.densities);
  EXPECT_EQ(a.pressure, b.pressure);
  EXPECT_EQ(a.curves, b.curves);
  EXPECT_EQ(a.optima, b.optima);
  EXPECT_EQ(a.doubleKernel, b.doubleKernel);
}

// The numeric column `name` of the table's rows whose text columns are (record, kernel).
std::vector<double> column(const DataTable& t, const std::string& record, KernelKind k, const std::string& name) {
  const auto c = static_cast<std::size_t>(std::find(t.columns.begin(), t.columns.end(), name) - t.columns.begin());
  EXPECT_LT(c, t.columns.size()) << name;
  std::vector<double> out;
  for (std::size_t i = 0; i < t.values.size(); ++i)
    if (t.text[i][0] == record && t.text[i][1] == kernelName(k)) out.push_back(t.values[i].at(c));
  return out;
}

TEST(KernelComparison, SixKernelsSampleOnceAndSortTheNeighbourhoodsOnce) {
  Workbench bench;
  const SceneParams p = small();
  run("kernel-comparison", p, bench);
  const WorkCounts c = bench.counts();
  EXPECT_EQ(c.stages.particles, 1);
  EXPECT_EQ(c.stages.probes, 1);
  EXPECT_EQ(c.stages.neighbourhoods, 1);
  // Each kernel recounts N_n within its own support on its own grid, then has densities and optima.
  EXPECT_EQ(c.stages.grid, 6);
  EXPECT_EQ(c.stages.geometry, 6);
  EXPECT_EQ(c.stages.densities, 6);
  EXPECT_EQ(c.stages.optima, 6);
  EXPECT_EQ(c.stages.doubleKernel, 0);
  EXPECT_EQ(c.probeCurves, 6 * 3 * p.perShell);
  EXPECT_EQ(c.wholeFieldRuns, 6 * 6);  // every kernel at N_n = 16, 32, … 512, once (pairs: no repeat)
}

// Each kernel's least E_r and its N_n, as the figure and its table show them, are those of a study of that
// kernel alone (its own sample, its own sort): sharing changes no number.
// The estimate counts the memory the kernels really add: one copy of the sample's sorted neighbourhoods
// (passed from study to study) and the widest transient once (the studies run one after another), every
// kernel's own tables in full. Each kernel's costs come from a study of its own, priced from scratch.
TEST(KernelComparison, TheEstimateCountsOneCopyOfTheNeighbourhoods) {
  const SceneParams p = small();
  Needs needs = makeScene("kernel-comparison")->needs(p);
  needs.fields.clear();  // the studies alone
  std::uint64_t want = 0, widest = 0, geometry = 0;
  for (std::size_t i = 0; i < needs.studies.size(); ++i) {
    Study own(needs.studies[i].params);
    const SweepCost c = own.pendingCost(true, false);
    ASSERT_FALSE(c.stages.empty());
    want += c.peakBytes - c.transientBytes - (i > 0 ? c.stages.front().bytes : 0);
    widest = std::max(widest, c.transientBytes);
    geometry = std::max(geometry, c.stages.front().bytes);
  }
  want += widest;
  ASSERT_GT(geometry, 0U);
  Workbench bench;
  EXPECT_EQ(bench.estimate(needs).bytes, want);
}

TEST(KernelComparison, EachKernelsNumbersAreThoseOfItsOwnStudy) {
  Workbench bench;
  const SceneParams p = small();
  const Rendered r = run("kernel-comparison", p, bench);
  for (std::size_t k = 0; k < kKernelKinds.size(); ++k) {
    const KernelKind kernel = kKernelKinds[k];
    SCOPED_TRACE(kernelName(kernel));
    StudyParams sp = shellStudy(p);
    sp.kernel = kernel;
    Study alone(sp);
    const std::vector<ProbeOptima>& o = alone.optima();
    const std::vector<double> ids = column(r.table, "optimum", kernel, "id");
    const std::vector<double> h = column(r.table, "optimum", kernel, "h");
    const std::vector<double> er = column(r.table, "optimum", kernel, "e_r");
    const std::vector<double> nn = column(r.table, "optimum", kernel, "n_ngb");
    ASSERT_EQ(ids.size(), o.size());
    std::array<std::vector<double>, 3> perShell;
    for (std::size_t q = 0; q < o.size(); ++q) {
      EXPECT_EQ(ids[q], static_cast<double>(alone.probes().ids[q]));
      EXPECT_EQ(h[q], o[q].byEr.h);
      EXPECT_EQ(er[q], o[q].byEr.errors.eR);
      EXPECT_EQ(nn[q], o[q].byEr.nNgb);
      perShell[static_cast<std::size_t>(alone.probes().shell[q])].push_back(o[q].byEr.errors.eR);
    }
    // Panel (a): kernel k's median dots (the third series of its bars) at the shells' medians.
    const Series& dots = r.figure.panels[0].series[3 * k + 2];
    ASSERT_EQ(dots.y.size(), 3U);
    for (std::size_t s = 0; s < 3; ++s) EXPECT_EQ(dots.y[s], median(perShell[s])) << "shell " << s;
  }
  // The kernels do differ: the least E_r of M4 and Wendland C6 are not one study's seen twice.
  EXPECT_NE(column(r.table, "optimum", KernelKind::M4, "h"), column(r.table, "optimum", KernelKind::WendlandC6, "h"));
}

// One study per kernel is kept: after the scene, the overlay with any kernel, a return to the first kernel
// and the scene again (under another kernel selection) recompute nothing, whole-field runs included, but
// the count of N_n on the grid of each study the neighbourhoods move back to (the last kernel keeps them).
TEST(KernelComparison, ReturningToAKernelOrToTheSceneRecomputesNothing) {
  Workbench bench;
  SceneParams p = small();
  run("overlay", p, bench);
  const WorkCounts first = bench.counts();
  run("kernel-comparison", p, bench);
  const WorkCounts all = bench.counts();
  EXPECT_EQ(all.stages.particles, first.stages.particles);
  EXPECT_EQ(all.stages.neighbourhoods, first.stages.neighbourhoods);
  EXPECT_EQ(all.stages.densities, first.stages.densities + 5);  // M4's were there
  int recounts = 0;
  for (const auto& [k, moved] : {std::pair{KernelKind::WendlandC6, 0}, {KernelKind::M5, 1}, {KernelKind::M4, 1}}) {
    SCOPED_TRACE(kernelName(k));
    p.kernel = k;
    run("overlay", p, bench);
    expectSameStages(bench.counts().stages, all.stages, recounts += moved);
  }
  p.kernel = KernelKind::WendlandC4;
  run("kernel-comparison", p, bench);
  expectSameStages(bench.counts().stages, all.stages, recounts + 6);
  EXPECT_EQ(bench.counts().wholeFieldRuns, all.wholeFieldRuns);
  // A new γ is new work: every kernel's pressures onward, and every whole field again.
  p.gamma = 2.0;
  run("kernel-comparison", p, bench);
  EXPECT_EQ(bench.counts().stages.pressure, all.stages.pressure + 6);
  EXPECT_EQ(bench.counts().stages.densities, all.stages.densities);
  EXPECT_EQ(bench.counts().wholeFieldRuns, 2 * all.wholeFieldRuns);
}

// Panel (c) shows the probe it is linked to: E_r against N_n of that probe for every kernel, its optimum
// marked, and the probe's dots in (a) and (b); by default the first probe (the middle shell's first).
TEST(KernelComparison, PanelCFollowsTheLinkedProbe) {
  Workbench bench;
  const SceneParams p = small();
  Rendered r = run("kernel-comparison", p, bench);
  ASSERT_EQ(r.probes.size(), 3 * p.perShell);
  EXPECT_EQ(r.linkedProbe, 0U);
  EXPECT_NE(r.probes[0].shell.find("middle"), std::string::npos) << r.probes[0].shell;
  const std::size_t q = 2 * p.perShell + 1;  // a probe of the outer shell
  const std::size_t seriesBefore = r.figure.panels[2].series.size();
  ASSERT_EQ(seriesBefore, 2 * kKernelKinds.size());  // a curve and its optimum per kernel
  ASSERT_TRUE(linkProbe(r, q));
  EXPECT_FALSE(linkProbe(r, q));  // shown already
  EXPECT_FALSE(linkProbe(r, r.probes.size()));
  const Panel& c = r.figure.panels[2];
  ASSERT_EQ(c.series.size(), seriesBefore);  // the same charts, new data
  EXPECT_NE(c.title.find("probe " + std::to_string(r.probes[q].id)), std::string::npos) << c.title;
  StudyParams sp = shellStudy(p);
  for (std::size_t k = 0; k < kKernelKinds.size(); ++k) {
    sp.kernel = kKernelKinds[k];
    Study alone(sp);
    const auto& ids = alone.probes().ids;
    const std::size_t at = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), r.probes[q].id) - ids.begin());
    ASSERT_LT(at, ids.size());
    const ErrorCurve& curve = alone.curves()[at].curve;
    const Series& line = c.series[2 * k];
    ASSERT_FALSE(line.x.empty());
    EXPECT_EQ(line.x.back(), curve.nNgb[curve.computed - 1]);
    EXPECT_EQ(line.y.back(), std::min(curve.eR[curve.computed - 1], 10.0));
    const Optimum& o = alone.optima()[at].byEr;
    EXPECT_EQ(c.series[2 * k + 1].x, std::vector<double>{static_cast<double>(o.nNgb)});
    EXPECT_EQ(c.series[2 * k + 1].y, std::vector<double>{o.errors.eR});
    EXPECT_EQ(r.figure.panels[0].series.back().y.at(k), o.errors.eR);  // its dot in (a)
  }
  // The mouse over the outer shell in (a) picks an outer probe.
  EXPECT_GE(nearestProbe(r, 0, 2.0, 0.5), 2 * p.perShell);
  EXPECT_LT(nearestProbe(r, 0, 1.0, 0.5), p.perShell);
}

// Study::shareSample takes only a sample that this study's own parameters would make, and changes nothing
// else: another N, seed or r_c is refused, and a shared study recounts, never sorts; the study it took the
// neighbourhoods from takes them back with its stages as they were, and if the holder is gone they are
// sorted again.
TEST(KernelComparison, AStudySharesOnlyItsOwnSample) {
  StudyParams sp = shellStudy(small());
  Study m4(sp);
  const std::vector<ProbeOptima> before = m4.optima();
  sp.kernel = KernelKind::M6;
  for (const auto change : {+[](StudyParams& q) { q.n += 1; }, +[](StudyParams& q) { q.seed += 1; },
                            +[](StudyParams& q) { q.rc *= 2.0; }}) {
    StudyParams other = sp;
    change(other);
    Study m6(other);
    EXPECT_THROW(m6.shareSample(m4), std::invalid_argument);
    EXPECT_EQ(m6.counts().particles, 0);
    EXPECT_FALSE(m6.hasNeighbourhoods());
  }
  Study m6(sp);
  m6.shareSample(m4);
  EXPECT_TRUE(m6.hasNeighbourhoods());
  EXPECT_EQ(m6.particles().positions().data(), m4.particles().positions().data());  // shared, not copied
  (void)m6.optima();
  EXPECT_EQ(m6.counts().particles, 0);
  EXPECT_EQ(m6.counts().neighbourhoods, 0);
  EXPECT_EQ(m6.counts().geometry, 1);
  EXPECT_NE(m6.grid().h(0), m4.grid().h(0));  // its own grid: M6's support is 3h
  // Back to M4, which had lent them: its own stages as they were, its field at any h as before.
  const StageCounts lent = m4.counts();
  const Vec3 field = m6.fieldAt(0, before[0].byEr.h);
  const std::vector<ProbeOptima>& again = m4.optima();
  ASSERT_EQ(again.size(), before.size());
  for (std::size_t q = 0; q < before.size(); ++q) EXPECT_EQ(again[q].byEr.h, before[q].byEr.h);
  EXPECT_EQ(m4.fieldAt(0, before[0].byEr.h), before[0].byEr.field);
  EXPECT_EQ(m6.fieldAt(0, before[0].byEr.h), field);  // and M6 takes them again
  const StageCounts c = m4.counts();
  EXPECT_EQ(c.neighbourhoods, lent.neighbourhoods);
  EXPECT_EQ(c.densities, lent.densities);
  EXPECT_EQ(c.optima, lent.optima);
  EXPECT_EQ(c.geometry, lent.geometry + 1);  // a recount on its own grid as they came back
  EXPECT_EQ(m6.counts().geometry, 2);        // and on M6's as they went there again
  EXPECT_EQ(m6.counts().neighbourhoods, 0);
}

TEST(KernelComparison, NeighbourhoodsLostWithTheirHolderAreSortedAgain) {
  StudyParams sp = shellStudy(small());
  Study m4(sp);
  const std::vector<ProbeOptima> before = m4.optima();
  {
    sp.kernel = KernelKind::WendlandC2;
    Study c2(sp);
    c2.shareSample(m4);
    (void)c2.optima();
    EXPECT_FALSE(Study(shellStudy(small())).hasNeighbourhoods());
  }
  EXPECT_FALSE(m4.hasNeighbourhoods());
  const int sorted = m4.counts().neighbourhoods;
  const std::vector<ProbeOptima>& again = m4.optima();
  EXPECT_EQ(m4.counts().neighbourhoods, sorted + 1);
  for (std::size_t q = 0; q < before.size(); ++q) EXPECT_EQ(again[q].byEr.h, before[q].byEr.h);
}

}  // namespace
}  // namespace sphx::scenes
