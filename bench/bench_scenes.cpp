// What a slider move costs before anything is drawn: the scene's computation on a warm Workbench at
// N = 10⁴ (fig. 3's overlay), for a change of γ, of k, of r_c and of N. Each iteration uses a new value,
// so nothing comes from a cache of an earlier value. build/release/bench/sphx_bench_scenes
#include <benchmark/benchmark.h>

#include <omp.h>

#include <string>
#include <string_view>

#include "scene.hpp"
#include "sphx/cost.hpp"

namespace {

using namespace sphx::scenes;

// With `asWindow`, the control the explorer passes (app/gui/computer.cpp): a cancel check, progress, the
// work estimate and the memory check before any work.
template <class Change>
void sliderMove(benchmark::State& state, Change change, sphx::KernelKind kernel = sphx::KernelKind::M4,
                bool asWindow = false) {
  Workbench bench;
  const auto scene = makeScene("overlay");
  SceneParams p;
  p.kernel = kernel;
  state.SetLabel(std::string(sphx::kernelName(kernel)) + (asWindow ? ", as the window" : ""));
  Control control;
  if (asWindow) {
    control.cancelled = [] { return false; };
    control.progress = [](std::string_view, double) {};
    control.started = [](const WorkEstimate&) {};
    control.memoryLimit = [] { return sphx::availableMemory(omp_get_max_threads()); };
  }
  (void)runScene(*scene, p, bench, "", control);  // warm: the sample, tree and densities exist
  int i = 0;
  for (auto _ : state) {
    change(p, ++i);
    benchmark::DoNotOptimize(runScene(*scene, p, bench, "", control));
  }
}

void BM_OverlayGamma(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.gamma = 5.0 / 3.0 + 1e-3 * i; });
}
void BM_OverlayRatio(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.ratio = 2.0 + 1e-3 * i; });
}
void BM_OverlayRc(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.rc = 0.25 + 1e-3 * i; });
}
void BM_OverlayN(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.n = 10000 + static_cast<std::size_t>(i); });
}
// The γ slider with each kernel (issue 14: ≤ 50 ms with every kernel); the argument is the KernelKind.
void BM_OverlayGammaKernel(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.gamma = 5.0 / 3.0 + 1e-3 * i; }, static_cast<sphx::KernelKind>(s.range(0)));
}
// γ and k as the window computes them (the estimate and the memory check included).
void BM_OverlayGammaAsWindow(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.gamma = 5.0 / 3.0 + 1e-3 * i; }, static_cast<sphx::KernelKind>(s.range(0)), true);
}
void BM_OverlayRatioAsWindow(benchmark::State& s) {
  sliderMove(s, [](SceneParams& p, int i) { p.ratio = 2.0 + 1e-3 * i; }, sphx::KernelKind::M4, true);
}
BENCHMARK(BM_OverlayGamma)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_OverlayGammaAsWindow)->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_OverlayRatioAsWindow)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_OverlayGammaKernel)->DenseRange(1, 5)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_OverlayRatio)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_OverlayRc)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_OverlayN)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
