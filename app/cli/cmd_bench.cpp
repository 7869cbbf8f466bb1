// sphx bench: timed runs of the core's workloads, side by side with the peers' scripts in bench/.
// Every run prints one JSON object as its last line.
#include <omp.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "sphx/estimators.hpp"
#include "sphx/sampler.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"

namespace sphx::cli {

namespace {

using Clock = std::chrono::steady_clock;

// `meter` (if any) hears "timed runs" after each run, and shows which run is going on.
template <class F>
std::vector<double> timeRuns(int repeat, F&& run, ProgressMeter* meter = nullptr) {
  std::vector<double> t;
  const ProgressSink sink = meter != nullptr ? meter->sink() : ProgressSink{};
  for (int i = 0; i < repeat; ++i) {
    if (meter != nullptr) meter->setContext("run " + std::to_string(i + 1) + " of " + std::to_string(repeat));
    const auto t0 = Clock::now();
    run(i);
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    if (sink) sink("timed runs", (i + 1.0) / repeat);
  }
  return t;
}

struct Report {
  std::string workload;
  std::size_t n = 0;
  double pairs = 0;
  std::vector<double> times;
  std::vector<std::pair<std::string, double>> extra;
  std::string kernel;  // the smoothing kernel's name, where the workload takes one
};

void print(const Report& r) {
  const double med = median(r.times);
  std::ostringstream os;
  os.precision(6);
  os << "{\"workload\": \"" << r.workload << "\", \"n\": " << r.n << ", \"pairs\": " << std::llround(r.pairs)
     << ", \"threads\": " << omp_get_max_threads() << ", \"repeat\": " << r.times.size() << ", \"median_s\": " << med
     << ", \"min_s\": " << *std::min_element(r.times.begin(), r.times.end())
     << ", \"pairs_per_s\": " << (med > 0 ? r.pairs / med : 0.0);
  for (const auto& [k, v] : r.extra) os << ", \"" << k << "\": " << v;
  if (!r.kernel.empty()) os << ", \"kernel\": \"" << r.kernel << "\"";
  os << "}";
  std::cout << os.str() << std::endl;
}

struct BenchArgs {
  std::string particles;
  double rc = 0.25;
  double gamma = 5.0 / 3.0;
  double h = 0.05;
  int repeat = 5;
  std::size_t perShell = 30;
  std::size_t hValues = 200;
  long long n = 1000000;
  std::size_t neighbours = 64;
  std::uint64_t seed = 1;
  double eta = 1.2;
  std::string kernel;
  bool quiet = false;
};

// The cost estimate (sphx/cost.hpp) against one measured sweep of a fresh sample, stage by stage:
// time from the clock, memory from the growth of the peak resident set (VmHWM) over the resident set
// before the sample was drawn. One sweep per process, as the peak only grows.
void benchCost(const BenchArgs& a) {
  const auto n = static_cast<std::size_t>(a.n);
  const std::uint64_t rss0 = processStatusBytes("VmRSS");
  StudyParams p;
  p.n = n;
  p.rc = a.rc;
  p.gamma = a.gamma;
  p.seed = a.seed;
  p.probes = ShellProbes{a.perShell};
  p.hValues = a.hValues;
  p.kernel = kernelOption(a.kernel);
  Study study(p);
  const auto t0 = Clock::now();
  const SweepCost est = study.cost();  // samples, selects the probes and plans the grid
  const double planS = std::chrono::duration<double>(Clock::now() - t0).count();
  Report r{"cost", n, 0, {}, {}, kernelName(p.kernel)};
  std::vector<double> measured;
  const auto stage = [&](auto&& f) {
    const auto s0 = Clock::now();
    f();
    measured.push_back(std::chrono::duration<double>(Clock::now() - s0).count());
  };
  stage([&] { (void)study.geometry(); });
  stage([&] { (void)study.densities(); });
  stage([&] { (void)study.pressure(); });
  stage([&] { (void)study.curves(); });
  stage([&] { (void)study.optima(); });
  double total = 0.0;
  for (const double t : measured) total += t;
  r.times = {total};
  const std::uint64_t hwm = processStatusBytes("VmHWM");
  const double bytes = hwm > rss0 ? static_cast<double>(hwm - rss0) : 0.0;
  r.extra = {{"grid_values", static_cast<double>(est.gridSize)},
             {"plan_s", planS},
             {"estimate_s", est.seconds()},
             {"measured_s", total},
             {"time_ratio", est.seconds() / total},
             {"estimate_bytes", static_cast<double>(est.peakBytes)},
             {"measured_bytes", bytes},
             {"memory_ratio", static_cast<double>(est.peakBytes) / bytes}};
  for (std::size_t i = 0; i < est.stages.size(); ++i) {
    r.extra.push_back({std::string(est.stages[i].stage) + "_estimate_s", est.stages[i].seconds});
    r.extra.push_back({std::string(est.stages[i].stage) + "_measured_s", measured[i]});
  }
  print(r);
}

void benchField(const BenchArgs& a) {
  const ParticleSet ps = ParticleSet::equalMass(readParticlesCsv(a.particles), 1.0);
  const IdList all = allParticles(ps.size());
  const KernelKind kernel = kernelOption(a.kernel);
  Report r{"field", ps.size(), 0, {}, {{"h", a.h}}, kernelName(kernel)};
  FieldEstimate f;
  ProgressMeter meter("sphx bench field", a.quiet);
  r.times = timeRuns(
      a.repeat, [&](int) { f = sphPressureField(ps, Polytrope{a.gamma}, UniformH{a.h}, all, kernel); }, &meter);
  for (const auto nn : f.neighbours) r.pairs += 2.0 * (nn + 1);  // density and force passes
  r.extra.push_back({"mean_neighbours", r.pairs / 2.0 / static_cast<double>(ps.size()) - 1.0});
  print(r);
}

// The η rule on a particle file: h_i = η (m_i/ρ_i)^{1/3} with ρ_i of eq. (4) at h_i, which is the
// summation density with h iterated to convergence (ρ_i = m_i η³/h_i³ at the root), tree included; then
// the whole field (h, ρ and ∇P/ρ) the same way.
void benchEta(const BenchArgs& a) {
  const Positions x = readParticlesCsv(a.particles);
  const Eigen::VectorXd m = Eigen::VectorXd::Constant(x.cols(), 1.0 / static_cast<double>(x.cols()));
  const KernelKind kernel = kernelOption(a.kernel);
  Report r{"eta", static_cast<std::size_t>(x.cols()), 0, {}, {{"eta", a.eta}}, kernelName(kernel)};
  std::vector<double> h;
  ProgressMeter meter("sphx bench eta", a.quiet);
  const std::vector<double> hTimes = timeRuns(
      a.repeat,
      [&](int) {
        const BucketTree tree(x, m);
        h = etaRuleH(tree, a.eta, {}, kernel);
      },
      &meter);
  FieldEstimate f;
  r.times = timeRuns(
      a.repeat,
      [&](int) {
        const ParticleSet ps = ParticleSet::equalMass(x, 1.0);
        f = sphPressureField(ps, Polytrope{a.gamma}, EtaRule{a.eta}, allParticles(ps.size()), kernel);
      },
      &meter);
  for (const auto nn : f.neighbours) r.pairs += 2.0 * (nn + 1);
  r.extra.push_back({"mean_neighbours", r.pairs / 2.0 / static_cast<double>(x.cols()) - 1.0});
  r.extra.push_back({"h_median_s", median(hTimes)});
  r.extra.push_back({"h_min_s", *std::min_element(hTimes.begin(), hTimes.end())});
  print(r);
}

void benchSweep(const BenchArgs& a) {
  const Positions x = readParticlesCsv(a.particles);
  StudyParams p;
  p.rc = a.rc;
  p.gamma = a.gamma;
  p.probes = ShellProbes{a.perShell};
  p.hValues = a.hValues;
  p.kernel = kernelOption(a.kernel);
  Report r{"sweep", static_cast<std::size_t>(x.cols()), 0, {}, {}, kernelName(p.kernel)};
  std::unique_ptr<Study> study;
  // The sweep reports its stages as sphx sweep does (--quiet: no sink at all), so the timings show
  // what progress costs.
  ProgressMeter meter("sphx bench sweep", a.quiet);
  r.times = timeRuns(
      a.repeat,
      [&](int) {
        study = std::make_unique<Study>(p);
        study->setParticles(x);
        study->setControl(WorkControl{{}, meter.sink()});
        study->optima();
      },
      &meter);
  // Re-γ: alternate between two exponents so each run really changes γ.
  StudyParams q = p;
  const std::vector<double> regamma = timeRuns(a.repeat, [&](int i) {
    q.gamma = a.gamma * (i % 2 == 0 ? 1.01 : 1.0);
    study->setParams(q);
    study->optima();
  });
  const SweepGeometry& g = study->geometry();
  // The density pass visits every pair once; each probe's curve visits its neighbours at every grid value.
  r.pairs = static_cast<double>(x.cols()) * static_cast<double>(x.cols());
  for (std::size_t pr = 0; pr < g.probes.size(); ++pr)
    for (std::size_t k = 0; k < study->curves()[pr].curve.computed; ++k) r.pairs += g.probes[pr].inside[k];
  r.extra = {{"regamma_median_s", median(regamma)},
             {"regamma_min_s", *std::min_element(regamma.begin(), regamma.end())},
             {"probes", static_cast<double>(g.probes.size())},
             {"grid_values", static_cast<double>(g.grid.size())},
             {"per_octave", static_cast<double>(g.grid.perOctave())},
             {"densities_recomputed_by_regamma", static_cast<double>(study->counts().densities - 1)}};
  print(r);
}

void benchUsual(const BenchArgs& a) {
  const auto n = static_cast<std::size_t>(a.n);
  const Positions x = samplePlummer(PlummerModel(a.rc), n, a.seed);
  const KernelKind kernel = kernelOption(a.kernel);
  Report r{"usual", n, 0, {}, {{"neighbours", static_cast<double>(a.neighbours)}}, kernelName(kernel)};
  ProgressMeter meter("sphx bench usual", a.quiet);
  r.times = timeRuns(
      a.repeat,
      [&](int) {
        const ParticleSet ps = ParticleSet::equalMass(x, 1.0);  // the tree build is part of the run
        const FieldEstimate f =
            sphPressureField(ps, Polytrope{a.gamma}, FixedNeighbours{a.neighbours}, allParticles(n), kernel);
        if (!f.field.allFinite()) throw std::runtime_error("non-finite field");
      },
      &meter);
  r.pairs = 2.0 * static_cast<double>(n) * static_cast<double>(a.neighbours + 1);
  print(r);
}

}  // namespace

void addBenchCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* bench = app.add_subcommand("bench", "time the core's workloads (one JSON line per run)");
  bench->require_subcommand(1);
  const auto repeat = [&args](CLI::App* c) {
    c->add_option("--repeat", args->repeat, "timed repetitions (the median is reported)")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    c->add_flag("--quiet", args->quiet, "no progress on stderr");
  };
  CLI::App* field = bench->add_subcommand("field", "whole field: SPH density and grad P/rho at all N, one h");
  field->add_option("--particles", args->particles, "particle CSV (x,y,z)")->required();
  field->add_option("--gamma", args->gamma, "polytropic exponent")->required()->transform(positiveReal());
  field->add_option("--h", args->h, "kernel size")->required()->transform(positiveReal());
  addKernelOption(*field, args->kernel);
  repeat(field);
  field->callback([args] { benchField(*args); });

  CLI::App* eta = bench->add_subcommand("eta", "the eta rule h = eta (m/rho)^(1/3): h (the iterated density), then the whole field");
  eta->add_option("--particles", args->particles, "particle CSV (x,y,z)")->required();
  eta->add_option("--gamma", args->gamma, "polytropic exponent")->transform(positiveReal())->capture_default_str();
  eta->add_option("--eta", args->eta, "eta")->transform(positiveReal())->capture_default_str();
  addKernelOption(*eta, args->kernel);
  repeat(eta);
  eta->callback([args] { benchEta(*args); });

  CLI::App* sweep = bench->add_subcommand("sweep", "E(h) curves and both optima for the shell probes");
  sweep->add_option("--particles", args->particles, "particle CSV (x,y,z)")->required();
  sweep->add_option("--rc", args->rc, "Plummer radius")->required()->transform(positiveReal());
  sweep->add_option("--gamma", args->gamma, "polytropic exponent")->required()->transform(positiveReal());
  sweep->add_option("--probes-per-shell", args->perShell, "probes per shell")->capture_default_str();
  sweep->add_option("--h-values", args->hValues, "grid values")->check(CLI::Range(2, 100000))->capture_default_str();
  addKernelOption(*sweep, args->kernel);
  repeat(sweep);
  sweep->callback([args] { benchSweep(*args); });

  CLI::App* cost = bench->add_subcommand(
      "cost", "the sweep's cost estimate against one measured sweep (time per stage and peak memory)");
  cost->add_option("--N", args->n, "number of particles")->check(CLI::Range(3LL, 100000000LL))->capture_default_str();
  cost->add_option("--rc", args->rc, "Plummer radius")->transform(positiveReal())->capture_default_str();
  cost->add_option("--gamma", args->gamma, "polytropic exponent")->transform(positiveReal())->capture_default_str();
  cost->add_option("--probes-per-shell", args->perShell, "probes per shell")->capture_default_str();
  cost->add_option("--h-values", args->hValues, "grid values")->check(CLI::Range(2, 100000))->capture_default_str();
  cost->add_option("--seed", args->seed, "sample seed")->capture_default_str();
  addKernelOption(*cost, args->kernel);
  cost->callback([args] { benchCost(*args); });

  CLI::App* usual = bench->add_subcommand("usual", "usual SPH: per-particle h for a neighbour count, then rho and force");
  usual->add_option("--N", args->n, "number of particles")->check(CLI::Range(3LL, 100000000LL))->capture_default_str();
  usual->add_option("--rc", args->rc, "Plummer radius")->transform(positiveReal())->capture_default_str();
  usual->add_option("--gamma", args->gamma, "polytropic exponent")->transform(positiveReal())->capture_default_str();
  usual->add_option("--neighbours", args->neighbours, "neighbours per particle")->capture_default_str();
  usual->add_option("--seed", args->seed, "sample seed")->capture_default_str();
  addKernelOption(*usual, args->kernel);
  repeat(usual);
  usual->callback([args] { benchUsual(*args); });
}

}  // namespace sphx::cli
