#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sphx/probes.hpp"
#include "sphx/sampler.hpp"

namespace sphx {
namespace {

TEST(Probes, ShellProbesAreTheNearestToEachShell) {
  const double rc = 0.5;
  const Positions x = samplePlummer(PlummerModel(rc), 3000, 3);
  const ProbeSet ps = selectProbes(x, rc, ShellProbes{30});
  ASSERT_EQ(ps.ids.size(), 90U);
  for (int s = 0; s < 3; ++s) {
    double worstChosen = 0.0;
    std::vector<bool> chosen(3000, false);
    for (std::size_t q = 0; q < 90; ++q)
      if (ps.shell[q] == s) {
        chosen[ps.ids[q]] = true;
        worstChosen = std::max(worstChosen, std::fabs(x.col(ps.ids[q]).norm() / rc - s));
      }
    for (Eigen::Index i = 0; i < 3000; ++i)
      if (!chosen[static_cast<std::size_t>(i)]) {
        EXPECT_GE(std::fabs(x.col(i).norm() / rc - s), worstChosen);
      }
  }
}

TEST(Probes, RadialSpreadCoversTheRadiiInOrder) {
  const Positions x = samplePlummer(PlummerModel(0.25), 2000, 4);
  const ProbeSet ps = selectProbes(x, 0.25, RadialSpread{100});
  ASSERT_EQ(ps.ids.size(), 100U);
  for (std::size_t q = 1; q < 100; ++q) EXPECT_LE(x.col(ps.ids[q - 1]).norm(), x.col(ps.ids[q]).norm());
  // The q-th probe sits at the (q + 1/2)/100 quantile of the radii.
  std::vector<double> r(2000);
  for (Eigen::Index i = 0; i < 2000; ++i) r[static_cast<std::size_t>(i)] = x.col(i).norm();
  std::sort(r.begin(), r.end());
  EXPECT_EQ(x.col(ps.ids[50]).norm(), r[1010]);
}

TEST(Probes, ExplicitAndAllAndBadInput) {
  const Positions x = samplePlummer(PlummerModel(0.25), 50, 5);
  EXPECT_EQ(selectProbes(x, 0.25, ExplicitProbes{{3, 1}}).ids, (IdList{3, 1}));
  EXPECT_EQ(selectProbes(x, 0.25, EveryParticle{}).ids.size(), 50U);
  EXPECT_THROW(selectProbes(x, 0.25, ExplicitProbes{{50}}), std::invalid_argument);
  EXPECT_THROW(selectProbes(x, 0.25, ShellProbes{51}), std::invalid_argument);
  EXPECT_THROW(selectProbes(x, 0.25, RadialSpread{0}), std::invalid_argument);
}

}  // namespace
}  // namespace sphx
