// sphx summary: the default job. Samples a Plummer sphere, evaluates the SPH pressure field at every
// particle and prints how good it is, zone by zone.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"
#include "sphx/sampler.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"

namespace sphx::cli {

namespace {
struct SummaryArgs {
  long long n = 10000;
  std::uint64_t seed = 1;
  ModelOptions model;
  double gamma = 5.0 / 3.0;
  double h = 0.0;
  std::size_t neighbours = 64;
  std::string kernel;
};

struct Zone {
  const char* label;
  double lo, hi;  // in units of r_c
};

void runSummary(const SummaryArgs& a) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const PlummerModel model = a.model.model();
  const Polytrope eos{a.gamma};
  const auto n = static_cast<std::size_t>(a.n);
  const ParticleSet particles = ParticleSet::equalMass(samplePlummer(model, n, a.seed), a.model.mass);
  const SmoothingRule rule = a.h > 0.0 ? SmoothingRule{UniformH{a.h}} : FixedNeighbours{a.neighbours};
  const KernelKind kernel = kernelOption(a.kernel);
  try {
    checkSmoothingRule(rule, n, kernel);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const FieldEstimate f = sphPressureField(particles, eos, rule, allParticles(n), kernel);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  std::printf("sphx summary: Plummer sphere, eq. (12): N = %zu, r_c = %g, M = %g, seed %llu%s\n", n, a.model.rc,
              a.model.mass, static_cast<unsigned long long>(a.seed),
              model.truncated() ? (", truncated at r_t = " + std::to_string(a.model.truncation)).c_str() : "");
  std::printf("  polytrope P = K rho^gamma, K = 1, gamma = %.6g; rho0 = %.6g\n", a.gamma, model.rho0());
  const double support = kernelConstants(kernel).support;
  if (a.h > 0.0)
    std::printf("  SPH eq. (3) with one h = %g for every particle, kernel %s (support %gh)\n", a.h,
                kernelName(kernel).c_str(), support);
  else
    std::printf("  usual SPH, eq. (3): per-particle h with %zu neighbours within %gh, kernel %s\n", a.neighbours,
                support, kernelName(kernel).c_str());
  std::printf("\n  %-10s %9s %8s %10s %12s %10s %10s %10s %10s\n", "r/r_c", "particles", "N_n", "h",
              "|rho/rho-1|", "E_r", "E_r p90", "E_mod", "E_dir");
  const Zone zones[] = {{"[0, 0.5)", 0.0, 0.5}, {"[0.5, 1.5)", 0.5, 1.5}, {"[1.5, 2.5)", 1.5, 2.5},
                        {"[2.5, inf)", 2.5, 1e300}, {"all", 0.0, 1e300}};
  for (const Zone& z : zones) {
    std::vector<double> nn, h, drho, er, emod, edir;
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 x = particles.positions().col(f.ids[k]);
      const double r = x.norm() / a.model.rc;
      if (r < z.lo || r >= z.hi) continue;
      const ErrorTerms t = decomposeError(exactPressureField(model, eos, x), f.field.col(static_cast<Eigen::Index>(k)));
      nn.push_back(f.neighbours[k]);
      h.push_back(f.h[k]);
      drho.push_back(std::fabs(f.rho[k] / model.density(x.norm()) - 1.0));
      er.push_back(t.eR);
      emod.push_back(t.eMod);
      edir.push_back(t.eDir);
    }
    std::printf("  %-10s %9zu %8.0f %10.4g %12.4f %10.4f %10.4f %10.4f %10.4f\n", z.label, er.size(), median(nn),
                median(h), median(drho), median(er), quantile(er, 0.9), median(emod), median(edir));
  }
  std::printf("\n  medians per zone; E_r, E_mod, E_dir are eqs. (9)-(11) as fractions (0.1 = 10 %%)\n");
  std::printf("  sampled and evaluated in %.3f s on %d threads\n", seconds, omp_get_max_threads());

  // The paper's study (Sect. 3.1) on the same particles: one h for all, optimised per probe.
  const auto t1 = Clock::now();
  StudyParams sp;
  sp.rc = a.model.rc;
  sp.mass = a.model.mass;
  sp.gamma = a.gamma;
  sp.kernel = kernel;
  sp.probes = ShellProbes{std::min<std::size_t>(30, n / 3)};
  sp.ratio = 2.0;
  Study study(sp);
  study.setParticles(particles.positions());
  const auto& opt = study.optima();
  const auto& dk = study.doubleKernel();
  const ProbeSet& probes = study.probes();
  std::printf("\n  one h for all particles, optimised per probe (%zu probes nearest each shell):\n",
              std::get<ShellProbes>(sp.probes).perShell);
  std::printf("  %-8s %14s %12s %14s %12s %16s\n", "r/r_c", "min E_r", "N_n % at it", "N_n % min E_mod",
              "E_dir there", "E_r, k = 2 (DK)");
  const double pct = 100.0 / static_cast<double>(n);
  for (int shell = 0; shell < 3; ++shell) {
    std::vector<double> er, nnR, nnM, edirM, erDk;
    for (std::size_t q = 0; q < probes.ids.size(); ++q) {
      if (probes.shell[q] != shell) continue;
      er.push_back(opt[q].byEr.errors.eR);
      nnR.push_back(opt[q].byEr.nNgb * pct);
      nnM.push_back(opt[q].byEmod.nNgb * pct);
      edirM.push_back(opt[q].byEmod.errors.eDir);
      erDk.push_back(dk[q].errors.eR);
    }
    std::printf("  %-8d %14.4f %12.1f %14.1f %12.4f %16.4f\n", shell, median(er), median(nnR), median(nnM),
                median(edirM), median(erDk));
  }
  std::printf("  medians per shell; DK: modulus at the E_mod-optimal h, direction at twice it\n");
  std::printf("  swept %zu values of h in %.3f s\n", study.geometry().grid.size(),
              std::chrono::duration<double>(Clock::now() - t1).count());
}
}  // namespace

void addSummaryCommand(CLI::App& app) {
  auto args = std::make_shared<SummaryArgs>();
  CLI::App* cmd = app.add_subcommand("summary", "sample a Plummer sphere and print how well SPH gets grad P/rho");
  cmd->add_option("--N", args->n, "number of particles")
      ->check(CLI::Range(2LL, 100000000LL).description("2 <= N <= 1e8"))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed")->capture_default_str();
  addModelOptions(*cmd, args->model, false);
  cmd->add_option("--gamma", args->gamma, "polytropic exponent (5/3 is accepted)")
      ->transform(positiveReal())
      ->capture_default_str();
  auto* h = cmd->add_option("--h", args->h, "one kernel size for every particle instead of --neighbours")
                ->transform(positiveReal());
  auto* nn = cmd->add_option("--neighbours", args->neighbours,
                             "neighbours within the kernel's support per particle (2h for m4; usual SPH)")
                 ->check(CLI::PositiveNumber)
                 ->capture_default_str();
  h->excludes(nn);
  addKernelOption(*cmd, args->kernel);
  cmd->callback([args] { runSummary(*args); });
}

}  // namespace sphx::cli
