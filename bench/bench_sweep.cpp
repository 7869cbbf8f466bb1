// The sweep from scratch per kernel (issue 14's target: wendland-c6 within 1.5x of m4), and each stage
// alone: N = 10⁴ Plummer, r_c = 0.25, seed 1, 30 probes per shell, 200 h values, γ = 5/3, as `sphx sweep`
// runs it. The sample and the probes are made once; each iteration builds the grid, neighbourhoods,
// densities, pressure, curves and optima anew. build/release/bench/sphx_bench_sweep
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "sphx/study.hpp"

namespace {

using namespace sphx;

StudyParams paperStudy(KernelKind kernel) {
  StudyParams p;
  p.kernel = kernel;
  return p;
}

void BM_SweepFromScratch(benchmark::State& state) {
  const auto kernel = static_cast<KernelKind>(state.range(0));
  Study sample(paperStudy(kernel));
  const ParticleSet& ps = sample.particles();
  const IdList probes = sample.probes().ids;
  // Per stage: the seconds of the last iteration.
  double tGrid = 0, tGeometry = 0, tDensities = 0, tRest = 0;
  for (auto _ : state) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    const HGrid grid = planSweepGrid(ps, probes, 200, kernel);
    const auto t1 = Clock::now();
    const SweepGeometry g = buildSweepGeometry(ps, probes, grid, kernel);
    const auto t2 = Clock::now();
    const DensityTable d = buildDensityTable(ps, grid, kernel);
    const auto t3 = Clock::now();
    const PressureTable a = buildPressureTable(d, Polytrope{5.0 / 3.0});
    const SweepContext c{ps, g, d, a, Polytrope{5.0 / 3.0}};
    const auto curves = computeCurves(c, PlummerModel(0.25));
    benchmark::DoNotOptimize(findOptima(c, curves));
    const auto t4 = Clock::now();
    const auto s = [](auto from, auto to) { return std::chrono::duration<double>(to - from).count(); };
    tGrid = s(t0, t1), tGeometry = s(t1, t2), tDensities = s(t2, t3), tRest = s(t3, t4);
  }
  state.SetLabel(kernelName(kernel));
  state.counters["grid_s"] = tGrid;
  state.counters["neighbourhoods_s"] = tGeometry;
  state.counters["densities_s"] = tDensities;
  state.counters["pressure_curves_optima_s"] = tRest;
}
BENCHMARK(BM_SweepFromScratch)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// What a γ change reruns (the explorer's γ slider, issue 14: ≤ 50 ms with every kernel): pressure, the
// curves and the optima on a fixed geometry and density table, each stage's median over the iterations.
void BM_GammaStages(benchmark::State& state) {
  const auto kernel = static_cast<KernelKind>(state.range(0));
  Study sample(paperStudy(kernel));
  const ParticleSet& ps = sample.particles();
  const IdList probes = sample.probes().ids;
  const HGrid grid = planSweepGrid(ps, probes, 200, kernel);
  const SweepGeometry g = buildSweepGeometry(ps, probes, grid, kernel);
  const DensityTable d = buildDensityTable(ps, grid, kernel);
  std::vector<double> tPressure, tCurves, tOptima;
  int i = 0;
  for (auto _ : state) {
    using Clock = std::chrono::steady_clock;
    const Polytrope eos{5.0 / 3.0 + 1e-3 * ++i};
    const auto t0 = Clock::now();
    const PressureTable a = buildPressureTable(d, eos);
    const auto t1 = Clock::now();
    const SweepContext c{ps, g, d, a, eos};
    const auto curves = computeCurves(c, PlummerModel(0.25));
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(findOptima(c, curves));
    const auto t3 = Clock::now();
    const auto ms = [](auto from, auto to) { return 1e3 * std::chrono::duration<double>(to - from).count(); };
    tPressure.push_back(ms(t0, t1)), tCurves.push_back(ms(t1, t2)), tOptima.push_back(ms(t2, t3));
  }
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  state.SetLabel(kernelName(kernel));
  state.counters["pressure_ms"] = median(tPressure);
  state.counters["curves_ms"] = median(tCurves);
  state.counters["optima_ms"] = median(tOptima);
}
BENCHMARK(BM_GammaStages)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(15);

}  // namespace

BENCHMARK_MAIN();
