// Kernel and estimator micro-benchmarks: build/release/bench/sphx_bench_kernels
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <cstdint>
#include <vector>

#include "sphx/estimators.hpp"
#include "sphx/field_engine.hpp"
#include "sphx/sampler.hpp"

namespace {

using namespace sphx;

void BM_CubicSplineEvaluate(benchmark::State& state) {
  double r = 0.0;
  double acc = 0.0;
  for (auto _ : state) {
    const KernelValue k = CubicSpline::evaluate(r, 1.0);
    acc += k.w + k.dwdr;
    r = r < 2.0 ? r + 1e-3 : 0.0;
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CubicSplineEvaluate);

// The benchmarks' Plummer samples (r_c = 0.25, seed 1), one per N, drawn once.
const Positions& plummer(std::size_t n) {
  static std::map<std::size_t, Positions> samples;
  auto it = samples.find(n);
  if (it == samples.end()) it = samples.emplace(n, samplePlummer(PlummerModel(0.25), n, 1)).first;
  return it->second;
}
const ParticleSet& plummer10k() {
  static const ParticleSet ps = ParticleSet::equalMass(plummer(10000), 1.0);
  return ps;
}

void BM_TreeBuild(benchmark::State& state) {
  const Positions& x = plummer(static_cast<std::size_t>(state.range(0)));
  std::vector<Neighbour> out;
  for (auto _ : state) {
    const NeighbourIndex index(x);
    index.nearest(x.col(0), 1, out);  // the tree is built on the first search
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_TreeBuild)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

// Whole field at N = 10⁴ and one h (the bench sweep of issue 3 measures the rest).
void BM_WholeFieldUniformH(benchmark::State& state) {
  const double h = static_cast<double>(state.range(0)) / 1000.0;
  const ParticleSet& ps = plummer10k();
  const IdList all = allParticles(ps.size());
  std::size_t pairs = 0;
  for (auto _ : state) {
    const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, UniformH{h}, all);
    pairs = 0;
    for (const auto n : f.neighbours) pairs += n + 1;
    benchmark::DoNotOptimize(f.field.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs);
  state.counters["pairs_per_s"] =
      benchmark::Counter(2.0 * static_cast<double>(pairs), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WholeFieldUniformH)->Arg(50)->Arg(150)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WholeFieldFixedNeighbours(benchmark::State& state) {
  const ParticleSet& ps = plummer10k();
  const IdList all = allParticles(ps.size());
  for (auto _ : state) {
    const FieldEstimate f =
        sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{static_cast<std::size_t>(state.range(0))}, all);
    benchmark::DoNotOptimize(f.field.data());
  }
}
BENCHMARK(BM_WholeFieldFixedNeighbours)->Arg(64)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// The (count+1)-th nearest neighbour of every particle, the search of usual SPH: nanoflann's k-d tree
// (one query per particle) against the engine's search (fixedNeighbourH: Kernels::nearest), on the same particles,
// both threads, tree builds included.
void BM_KnnNanoflann(benchmark::State& state) {
  const Positions& x = plummer(static_cast<std::size_t>(state.range(0)));
  const auto n = static_cast<std::ptrdiff_t>(x.cols());
  for (auto _ : state) {
    const NeighbourIndex index(x);
    double sum = 0.0;
#pragma omp parallel reduction(+ : sum)
    {
      std::vector<Neighbour> out;
#pragma omp for schedule(dynamic, 256)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        index.nearest(x.col(i), 66, out);  // the particle itself and 65 others
        sum += out.back().dist2;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_KnnNanoflann)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KnnEngine(benchmark::State& state) {
  const Positions& x = plummer(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    const BucketTree tree(x, Eigen::VectorXd::Ones(x.cols()));
    const std::vector<double> h = fixedNeighbourH(tree, 64);
    benchmark::DoNotOptimize(h.data());
  }
  state.SetItemsProcessed(state.iterations() * x.cols());
}
BENCHMARK(BM_KnnEngine)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The two slow operations of every pair term: the square root (density and force) and the division
// (force), in the widest vectors the machine has, on data in the first-level cache. Items are lanes:
// the rate bounds the pair terms per second of the whole-field engine.
__attribute__((target_clones("avx512f", "avx2", "default"))) void sqrtAll(const double* x, double* y, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) y[i] = std::sqrt(x[i]);
}
__attribute__((target_clones("avx512f", "avx2", "default"))) void divAll(const double* x, double* y, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) y[i] = 1.5 / x[i];
}
template <void (*Op)(const double*, double*, std::size_t)>
void BM_VectorLanes(benchmark::State& state) {
  std::vector<double> x(2048), y(2048);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 1.0 + 1e-3 * static_cast<double>(i);
  for (auto _ : state) {
    Op(x.data(), y.data(), x.size());
    benchmark::DoNotOptimize(y.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(x.size()));
}
BENCHMARK(BM_VectorLanes<sqrtAll>)->Name("BM_SqrtLanes");
BENCHMARK(BM_VectorLanes<divAll>)->Name("BM_DivLanes");

// The machine's flop limit: fused multiply-adds on independent chains of 8 lanes (one AVX-512
// register or two AVX2 ones; 6 chains cover the FMA latency times the pipes, so nothing waits), in the
// widest vectors the machine has. Items are FMA lanes (2 flops each). Multiplies and FMAs share these
// pipes, so their rate bounds every pair term. (This file is built with FMA contraction on.)
using Lanes8 = double __attribute__((vector_size(64)));
constexpr int kChains = 6;
__attribute__((target_clones("avx512f", "arch=x86-64-v3", "default"))) double fmaChains(std::int64_t reps) {
  Lanes8 a[kChains];
  for (int k = 0; k < kChains; ++k) a[k] = Lanes8{} + (2.0 + k);  // away from the fixed point c / (1 − m) = 1
  const Lanes8 m = Lanes8{} + 0.999999, c = Lanes8{} + 1e-6;
  for (std::int64_t r = 0; r < reps; ++r)
    for (int k = 0; k < kChains; ++k) a[k] = a[k] * m + c;
  double sum = 0.0;
  for (int k = 0; k < kChains; ++k)
    for (int l = 0; l < 8; ++l) sum += a[k][l];
  return sum;
}
void BM_FmaLanes(benchmark::State& state) {
  constexpr std::int64_t kReps = 4096;
  for (auto _ : state) {
    std::int64_t reps = kReps;
    benchmark::DoNotOptimize(reps);  // else the pure call is hoisted out of the timing loop
    benchmark::DoNotOptimize(fmaChains(reps));
  }
  state.SetItemsProcessed(state.iterations() * kReps * kChains * 8);
  state.SetLabel(__builtin_cpu_supports("avx512f") != 0 ? "AVX-512"
                 : __builtin_cpu_supports("fma") != 0   ? "AVX2 + FMA"
                                                        : "no FMA: multiply and add");
}
BENCHMARK(BM_FmaLanes);

BENCHMARK_MAIN();
