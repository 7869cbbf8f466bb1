// The sweep with every kernel (issue 14): on the grid against the O(N²) oracle, which writes each kernel
// again; between grid values against the whole-field engine; and the Study's stages when the kernel changes.
// The global optimum per kernel is held to a dense brute-force scan in tests/oracle/test_global_optimum.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "oracle/brute_force.hpp"
#include "sphx/study.hpp"

namespace sphx {
namespace {

StudyParams smallStudy(KernelKind kernel) {
  StudyParams p;
  p.n = 1200;
  p.rc = 0.25;
  p.seed = 41;
  p.probes = ShellProbes{3};
  p.hValues = 120;
  p.kernel = kernel;
  return p;
}

class SweepKernel : public ::testing::TestWithParam<KernelKind> {};

// On the grid the sweep is eq. (3) with one h and the kernel's own support and shape: the oracle to 1e-12
// of Σ|terms|, and N_n counts exactly the particles inside ζh.
TEST_P(SweepKernel, FieldOnGridMatchesOracle) {
  const KernelKind kernel = GetParam();
  Study s(smallStudy(kernel));
  const SweepGeometry& g = s.geometry();
  ASSERT_EQ(g.kernel, kernel);
  const SweepContext c{s.particles(), g, s.densities(), s.pressure(), Polytrope{5.0 / 3.0}};
  double worst = 0.0;
  for (std::size_t k = static_cast<std::size_t>(kernel); k < g.grid.size(); k += 11) {
    const oracle::Field o = oracle::pressureField(s.particles().positions(), s.particles().masses(),
                                                  std::vector<double>(s.particles().size(), g.grid.h(k)), 5.0 / 3.0,
                                                  kernel);
    for (std::size_t p = 0; p < g.probes.size(); ++p) {
      const ParticleId i = g.probes[p].id;
      const double diff = (sweepFieldOnGrid(c, p, k) - o.value.col(i)).norm();
      if (o.scale[i] > 0.0) worst = std::max(worst, diff / o.scale[i]);
      EXPECT_LE(diff, 1e-12 * o.scale[i]) << kernelName(kernel) << " k " << k << " p " << p;
      EXPECT_EQ(g.probes[p].inside[k], o.neighbours[i]) << kernelName(kernel) << " k " << k;
    }
  }
  RecordProperty("worst", std::to_string(worst));
}

// Between grid values: against the whole-field engine (k-d tree, cluster kernels) at the same h, and N_n.
TEST_P(SweepKernel, FieldBetweenGridValuesIsCloseToTheEngine) {
  const KernelKind kernel = GetParam();
  Study s(smallStudy(kernel));
  const SweepGeometry& g = s.geometry();
  const SweepContext c{s.particles(), g, s.densities(), s.pressure(), Polytrope{5.0 / 3.0}};
  double worst = 0.0;
  for (std::size_t k = 1; k + 1 < g.grid.mainSize(); k += 7) {
    const double h = g.grid.h(k) * std::pow(2.0, 0.41 / g.grid.perOctave());
    const FieldEstimate direct = sphPressureField(s.particles(), Polytrope{5.0 / 3.0}, UniformH{h}, s.probes().ids, kernel);
    const oracle::Field o = oracle::pressureField(s.particles().positions(), s.particles().masses(),
                                                  std::vector<double>(s.particles().size(), h), 5.0 / 3.0, kernel);
    for (std::size_t p = 0; p < g.probes.size(); ++p) {
      const Vec3 d = direct.field.col(static_cast<Eigen::Index>(p));
      worst = std::max(worst, (sweepFieldAt(c, p, h) - d).norm() / o.scale[g.probes[p].id]);
      EXPECT_EQ(sweepNeighbours(g, p, h), direct.neighbours[p]) << kernelName(kernel) << " h " << h;
    }
  }
  RecordProperty("worst_interpolation_error", std::to_string(worst));
  EXPECT_LT(worst, 1e-6) << kernelName(kernel) << ", relative to the sum of |terms|";
}

// The grid is planned in the kernel's support: its first value has no neighbour inside ζh_0 for any probe,
// and the main grid ends where the probe that needs the largest h has about half of N inside.
TEST_P(SweepKernel, TheGridIsPlannedInTheKernelsSupport) {
  const KernelKind kernel = GetParam();
  Study s(smallStudy(kernel));
  const SweepGeometry& g = s.geometry();
  const double zeta = oracle::supportOf(kernel);
  std::uint32_t least = UINT32_MAX;
  for (const ProbeNeighbourhood& nb : g.probes) {
    EXPECT_EQ(nb.inside[0], 0U);
    EXPECT_GE(nb.r.front(), zeta * g.grid.h(0));
    least = std::min(least, nb.inside[g.grid.mainSize() - 1]);
  }
  const double half = 0.5 * static_cast<double>(s.particles().size());
  EXPECT_GT(least, 0.8 * half);
  EXPECT_LT(least, 1.25 * half);
}

INSTANTIATE_TEST_SUITE_P(Kernels, SweepKernel, ::testing::ValuesIn(kKernelKinds),
                         [](const auto& param) {
                           std::string name = kernelName(param.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// A new kernel re-plans the grid, recounts N_n and recomputes the densities and what follows; it
// re-samples nothing, selects no probe and sorts no neighbourhood. The results equal a study that starts
// with that kernel, bit for bit.
TEST(SweepKernels, ChangingTheKernelRecomputesDensitiesButNoSampleAndNoNeighbourhood) {
  Study s(smallStudy(KernelKind::M4));
  s.doubleKernel();
  const StageCounts first = s.counts();
  EXPECT_EQ(first.neighbourhoods, 1);
  StudyParams p = s.params();
  p.kernel = KernelKind::WendlandC6;
  s.setParams(p);
  s.doubleKernel();
  const StageCounts c = s.counts();
  EXPECT_EQ(c.particles, first.particles);
  EXPECT_EQ(c.probes, first.probes);
  EXPECT_EQ(c.neighbourhoods, first.neighbourhoods);  // no distance sorted again
  EXPECT_EQ(c.grid, first.grid + 1);
  EXPECT_EQ(c.geometry, first.geometry + 1);  // N_n recounted within 2h on the new grid
  EXPECT_EQ(c.densities, first.densities + 1);
  EXPECT_EQ(c.pressure, first.pressure + 1);
  EXPECT_EQ(c.curves, first.curves + 1);
  EXPECT_EQ(c.optima, first.optima + 1);

  Study fresh(p);
  ASSERT_EQ(fresh.optima().size(), s.optima().size());
  EXPECT_EQ(fresh.geometry().grid.size(), s.geometry().grid.size());
  for (std::size_t q = 0; q < s.optima().size(); ++q) {
    EXPECT_EQ(fresh.geometry().probes[q].inside, s.geometry().probes[q].inside);
    EXPECT_EQ(fresh.optima()[q].byEr.h, s.optima()[q].byEr.h) << "probe " << q;
    EXPECT_EQ(fresh.optima()[q].byEmod.h, s.optima()[q].byEmod.h) << "probe " << q;
    EXPECT_EQ(fresh.doubleKernel()[q].field, s.doubleKernel()[q].field) << "probe " << q;
  }
  // And back: the M4 results of a study that never left M4.
  p.kernel = KernelKind::M4;
  s.setParams(p);
  Study m4(p);
  for (std::size_t q = 0; q < s.optima().size(); ++q) EXPECT_EQ(m4.optima()[q].byEr.h, s.optima()[q].byEr.h);
  EXPECT_EQ(s.counts().neighbourhoods, first.neighbourhoods);
}

// The η rule and the fixed count of the double kernel's modulus take the kernel: the η rule's h solves
// Σ m f(r/h) = m η³/σ with the kernel's own f and σ, as the whole-field engine's η rule does.
TEST(SweepKernels, TheModulusRulesTakeTheKernel) {
  for (const KernelKind kernel : {KernelKind::M5, KernelKind::WendlandC2}) {
    StudyParams p = smallStudy(kernel);
    p.modulus = ModulusFromEta{1.2};
    Study s(p);
    const FieldEstimate eta = sphPressureField(s.particles(), Polytrope{5.0 / 3.0}, EtaRule{1.2}, s.probes().ids, kernel);
    for (std::size_t q = 0; q < s.probes().ids.size(); ++q)
      EXPECT_NEAR(s.doubleKernel()[q].hMod, eta.h[q], 1e-9 * eta.h[q]) << kernelName(kernel) << " probe " << q;
    p.modulus = ModulusFromCount{60};
    s.setParams(p);
    for (std::size_t q = 0; q < s.probes().ids.size(); ++q)
      EXPECT_EQ(s.doubleKernel()[q].nNgbMod, 60U) << kernelName(kernel) << " probe " << q;
  }
}

}  // namespace
}  // namespace sphx
