// Cost estimates, progress and the memory refusal: the planned grid is the sweep's grid; the memory
// estimate is the size of the arrays the stages really hold; the loops report every stage to its end;
// the tracker's arithmetic; a refusal comes before any stage runs; the memory limits are read.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <mutex>
#include <new>
#include <string>

#include "sphx/cancel.hpp"
#include "sphx/cost.hpp"
#include "sphx/progress.hpp"
#include "sphx/sampler.hpp"
#include "sphx/study.hpp"

namespace sphx {
namespace {

StudyParams smallStudy(std::size_t n, std::size_t hValues) {
  StudyParams p;
  p.n = n;
  p.hValues = hValues;
  return p;
}

template <class V>
double bytesOf(const V& v) {
  return static_cast<double>(v.capacity() * sizeof(typename V::value_type));
}

// The grid from order statistics (planSweepGrid) is the grid the full sort gives, for sizes where the
// 50 % count clamps and where it does not.
TEST(Cost, ThePlannedGridIsTheSweepsGrid) {
  for (const std::size_t n : {3, 4, 7, 500, 3000}) {
    const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(0.25), n, 3), 1.0);
    IdList probes = {0, static_cast<ParticleId>(n - 1), static_cast<ParticleId>(n / 2)};
    const HGrid plan = planSweepGrid(ps, probes, 50, KernelKind::M4);
    // The old path: every distance sorted, the ends read off the sorted list.
    const SweepGeometry g = buildSweepGeometry(ps, probes, 50, KernelKind::M4);
    ASSERT_EQ(plan.size(), g.grid.size()) << n;
    EXPECT_EQ(plan.perOctave(), g.grid.perOctave()) << n;
    EXPECT_EQ(plan.h(0), g.grid.h(0)) << n;
    // h0 from the sorted neighbourhoods: just below the nearest non-coincident neighbour of any probe.
    double nearest = std::numeric_limits<double>::infinity();
    for (const ProbeNeighbourhood& nb : g.probes)
      for (const double r : nb.r)
        if (r > 0.0) nearest = std::min(nearest, r);
    EXPECT_EQ(plan.h(0), 0.99 * 0.5 * nearest) << n;
    // Every probe keeps every other particle (the grid reaches past the farthest).
    for (const ProbeNeighbourhood& nb : g.probes) EXPECT_EQ(nb.j.size(), n - 1) << n;
  }
}

// The estimate of each stage's memory is the size of the arrays it holds once computed.
TEST(Cost, TheMemoryEstimateIsWhatTheStagesHold) {
  StudyParams p = smallStudy(4000, 80);
  Study study(p);
  const SweepCost c = study.cost();
  (void)study.optima();
  double geometry = 0.0;
  for (const ProbeNeighbourhood& nb : study.geometry().probes)
    geometry += bytesOf(nb.j) + bytesOf(nb.d2) + bytesOf(nb.r) + bytesOf(nb.mux) + bytesOf(nb.muy) + bytesOf(nb.muz) +
                bytesOf(nb.lnR) + bytesOf(nb.inside);
  const double densities = bytesOf(study.densities().lnRho) + bytesOf(study.densities().slope);
  const double pressure = bytesOf(study.pressure().a);
  double curves = 0.0;
  for (const ProbeCurves& pc : study.curves()) {
    const ErrorCurve& cv = pc.curve;
    curves += bytesOf(cv.eR) + bytesOf(cv.eMod) + bytesOf(cv.eDir) + bytesOf(cv.cosTheta) + bytesOf(cv.nNgb) +
              bytesOf(cv.flags) + bytesOf(cv.field);
  }
  ASSERT_EQ(c.stages.size(), 5U);
  EXPECT_EQ(c.gridSize, study.geometry().grid.size());
  EXPECT_NEAR(static_cast<double>(c.stages[0].bytes), geometry, 0.01 * geometry);
  EXPECT_NEAR(static_cast<double>(c.stages[1].bytes), densities, 0.01 * densities);
  EXPECT_NEAR(static_cast<double>(c.stages[2].bytes), pressure, 0.01 * pressure);
  EXPECT_NEAR(static_cast<double>(c.stages[3].bytes), curves, 0.05 * curves);
  EXPECT_GE(c.peakBytes, c.stages[0].bytes + c.stages[1].bytes + c.stages[2].bytes + c.stages[3].bytes);
  EXPECT_LT(static_cast<double>(c.peakBytes), 1.2 * (geometry + densities + pressure + curves));
}

// What is cached costs nothing; a new γ costs the pressure, curves and optima but no new memory.
TEST(Cost, PendingCostCountsOnlyWhatWillRun) {
  StudyParams p = smallStudy(2000, 40);
  Study study(p);
  const SweepCost all = study.cost();
  const SweepCost first = study.pendingCost();
  EXPECT_EQ(first.peakBytes, all.peakBytes - all.particleBytes);
  EXPECT_DOUBLE_EQ(first.seconds(), all.seconds());
  (void)study.optima();
  const SweepCost none = study.pendingCost();
  EXPECT_EQ(none.seconds(), 0.0);
  EXPECT_EQ(none.peakBytes, 0U);
  p.gamma = 1.4;
  study.setParams(p);
  const SweepCost regamma = study.pendingCost();
  EXPECT_EQ(regamma.stages[0].seconds, 0.0);
  EXPECT_EQ(regamma.stages[1].seconds, 0.0);
  EXPECT_GT(regamma.stages[2].seconds, 0.0);
  EXPECT_GT(regamma.stages[3].seconds, 0.0);
  EXPECT_GT(regamma.stages[4].seconds, 0.0);
  EXPECT_EQ(regamma.peakBytes, 0U);  // each stage that reruns frees its value first
  EXPECT_EQ(study.pendingCost(false).stages[4].seconds, 0.0);  // through the curves only
}

// A limit below the estimate refuses before any stage past the plan runs; the message gives both sizes.
TEST(Cost, ARefusalComesBeforeAnyStageRuns) {
  StudyParams p = smallStudy(3000, 40);
  Study study(p);
  study.setMemoryLimit([] { return MemoryLimit{1000000, "a test limit"}; });
  try {
    (void)study.optima();
    FAIL() << "not refused";
  } catch (const MemoryRefused& e) {
    EXPECT_EQ(e.limit().bytes, 1000000U);
    EXPECT_GT(e.need(), 1000000U);
    EXPECT_NE(std::string(e.what()).find("more than the 1 MB available (a test limit)"), std::string::npos) << e.what();
  }
  EXPECT_EQ(study.counts().geometry, 0);
  EXPECT_EQ(study.counts().densities, 0);
  study.setMemoryLimit([] { return MemoryLimit{}; });
  EXPECT_NO_THROW((void)study.optima());
  EXPECT_EQ(study.counts().geometry, 1);
}

// Every stage reports fractions that never fall and end at exactly 1; the stages come in order.
TEST(Progress, EveryStageReportsToItsEnd) {
  StudyParams p = smallStudy(3000, 40);
  Study study(p);
  std::mutex m;
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> seen;
  study.setControl(WorkControl{{}, [&](std::string_view stage, double f) {
                                 const std::lock_guard<std::mutex> lock(m);
                                 const std::string s(stage);
                                 if (order.empty() || order.back() != s) order.push_back(s);
                                 seen[s].push_back(f);
                               }});
  (void)study.optima();
  const std::vector<std::string> expected = {"planning the h grid", "neighbourhoods", "densities", "pressure", "curves",
                                             "optima"};
  EXPECT_EQ(order, expected);
  for (const auto& [stage, fs] : seen) {
    ASSERT_FALSE(fs.empty()) << stage;
    EXPECT_EQ(fs.back(), 1.0) << stage;
    for (std::size_t i = 1; i < fs.size(); ++i) EXPECT_GE(fs[i], fs[i - 1]) << stage;
    EXPECT_LE(fs.size(), 2050U) << stage;  // a bounded number of reports
  }
  EXPECT_GT(seen["densities"].size(), 100U);  // fine-grained where the time goes
}

// The tracker: the fraction of the plan by estimated time, the time left scaled by how the run compares
// with its estimate, stages skipped when a later one reports, and a stage outside the plan by its rate.
TEST(Progress, TheTrackerWeighsStagesByTheirEstimates) {
  ProgressTracker t({{"a", 10.0}, {"b", 30.0}});
  t.update("a", 0.5, 10.0);  // half of a (5 s estimated) took 10 s: twice the estimate
  EXPECT_DOUBLE_EQ(t.fraction(), 5.0 / 40.0);
  EXPECT_DOUBLE_EQ(t.secondsLeft(), 35.0 * 2.0);
  t.update("b", 0.5, 30.0);  // 25 s estimated done in 30 s
  EXPECT_DOUBLE_EQ(t.fraction(), 25.0 / 40.0);
  EXPECT_DOUBLE_EQ(t.secondsLeft(), 15.0 * 1.2);
  ProgressTracker skip({{"a", 10.0}, {"b", 10.0}, {"c", 20.0}});
  skip.update("c", 0.25, 1.0);  // a and b were cached
  EXPECT_DOUBLE_EQ(skip.fraction(), 25.0 / 40.0);
  EXPECT_TRUE(skip.planned());
  ProgressTracker own;
  own.update("x", 0.0, 2.0);
  own.update("x", 0.25, 3.0);  // a quarter in 1 s
  EXPECT_FALSE(own.planned());
  EXPECT_DOUBLE_EQ(own.secondsLeft(), 3.0);
  // A repetition of a planned stage moves to its next entry.
  ProgressTracker rep({{"run", 5.0}, {"run", 5.0}});
  rep.update("run", 1.0, 5.0);
  rep.update("run", 0.2, 6.0);
  EXPECT_DOUBLE_EQ(rep.fraction(), 6.0 / 10.0);
  // A report that falls back before the stage ended is late, not a repetition.
  ProgressTracker late({{"run", 5.0}, {"run", 5.0}});
  late.update("run", 0.5, 1.0);
  late.update("run", 0.4, 1.1);
  EXPECT_DOUBLE_EQ(late.fraction(), 2.0 / 10.0);
}

// An exception inside an OpenMP loop reaches the caller (instead of the runtime's abort).
TEST(Progress, AnExceptionInsideAParallelLoopReachesTheCaller) {
  LoopErrors errors;
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < 64; ++i) {
    if (errors.failed()) continue;
    errors.capture([&] {
      if (i == 7) throw std::bad_alloc();
    });
  }
  EXPECT_THROW(errors.rethrow(), std::bad_alloc);
}

TEST(Cost, ByteSizesParse) {
  EXPECT_EQ(parseByteSize("2000000000"), 2000000000U);
  EXPECT_EQ(parseByteSize("1.5G"), 1500000000U);
  EXPECT_EQ(parseByteSize("800M"), 800000000U);
  EXPECT_EQ(parseByteSize("64k"), 64000U);
  EXPECT_EQ(parseByteSize("2GiB"), 2147483648U);
  EXPECT_EQ(parseByteSize("512MiB"), 536870912U);
  EXPECT_EQ(parseByteSize("3GB"), 3000000000U);
  EXPECT_THROW(parseByteSize("12 parsecs"), std::invalid_argument);
  EXPECT_THROW(parseByteSize("-5G"), std::invalid_argument);
  EXPECT_THROW(parseByteSize("0"), std::invalid_argument);
  EXPECT_THROW(parseByteSize("1e400"), std::invalid_argument);
}

// MemAvailable bounds the limit; an address-space limit (ulimit -v) set in a child process lowers it
// to about what is left under it.
TEST(Cost, TheMemoryLimitIsRead) {
  const MemoryLimit here = availableMemory(1);
  std::uint64_t memAvailable = 0;
  {
    std::ifstream f("/proc/meminfo");
    std::string key;
    std::uint64_t kb = 0;
    std::string unit;
    while (f >> key >> kb >> unit)
      if (key == "MemAvailable:") memAvailable = kb * 1024;
  }
  ASSERT_GT(memAvailable, 0U);
  EXPECT_LE(here.bytes, memAvailable + (256ULL << 20U));  // MemAvailable moves between the two reads
  const pid_t pid = fork();
  if (pid == 0) {
    std::uint64_t vm = 0;
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
      if (line.rfind("VmSize:", 0) == 0) vm = std::stoull(line.substr(7)) * 1024;
    const rlimit r{vm + (600ULL << 20U), vm + (600ULL << 20U)};
    if (setrlimit(RLIMIT_AS, &r) != 0) _exit(3);
    const MemoryLimit l = availableMemory(1);
    // 600 MB less one thread's reserve (72 MB), give or take what reading the files allocated.
    const bool ok = l.source.find("address-space") != std::string::npos && l.bytes < (600ULL << 20U) &&
                    l.bytes > (400ULL << 20U);
    _exit(ok ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace sphx

namespace sphx {
namespace {

// A refusal thrown inside a parallel stage reaches the caller as the exception it is (before, the η
// rule's refusal inside the double-kernel stage ended the process).
TEST(Progress, ARefusalInsideAParallelStageReachesTheCaller) {
  Positions x = samplePlummer(PlummerModel(0.25), 2000, 5);
  Positions withPile(3, x.cols() + 9);
  withPile << x, Positions::Zero(3, 9);  // ten particles on one point with the one nearest the centre
  withPile.rightCols(10).colwise() = Vec3(1e-6, 0.0, 0.0);
  StudyParams p;
  p.n = static_cast<std::size_t>(withPile.cols());
  p.hValues = 40;
  p.modulus = ModulusFromEta{1.2};  // π η³ ≈ 5.4 particle masses: less than the pile
  Study study(p);
  study.setParticles(withPile);
  EXPECT_THROW((void)study.doubleKernel(), std::invalid_argument);
}

}  // namespace
}  // namespace sphx
