// sphx sweep: E_r, E_mod, E_dir and N_n against h for probe particles (the paper's Sect. 3.1), and the
// h that minimises E_r and E_mod for each. Under mpirun -np K the sample is shared among the ranks
// (sphx/sweep_shared.hpp): each computes its particles' density rows and field terms, rank 0 writes, and
// the output is the same bytes for every K.
#include <cstdio>
#include <iostream>
#include <memory>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "mpi_session.hpp"
#include "optima_csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "sphx/study.hpp"
#include "sphx/sweep_shared.hpp"

namespace sphx::cli {

namespace {
struct SweepArgs {
  std::string particles;
  double rc = 0.25;
  double gamma = 0.0;
  double mass = 1.0;
  std::size_t perShell = 30;
  std::string probes;
  std::size_t hValues = 200;
  std::string out;
  std::string optima;
  std::string crossings;
  std::string window = "0:100";
  std::string emodChoice = "nearest-er";
  std::string kernel;
  RunOptions run;
};

void runSweep(const SweepArgs& a) {
  const MpiSession mpi(true);  // only under a launcher: then the sweep is shared among the ranks
  const bool writer = mpi.rank() == 0;
  ProgressMeter meter(mpi.size() > 1 ? "sphx sweep (" + std::to_string(mpi.size()) + " ranks)" : std::string("sphx sweep"),
                      a.run.quiet || !writer);
  // Every rank reads the particles and checks the arguments alike, so bad input stops them all here.
  Positions x = readParticlesCsv(a.particles, meter.sink());
  const std::size_t n = static_cast<std::size_t>(x.cols());
  StudyParams p;
  p.rc = a.rc;
  p.gamma = a.gamma;
  p.mass = a.mass;
  p.hValues = a.hValues;
  p.kernel = kernelOption(a.kernel);
  p.optimum = optimumOptions(a.window, a.emodChoice);
  if (n < 3) throw UsageError(a.particles + " has " + std::to_string(n) + " particles; a sweep needs at least 3");
  if (!a.probes.empty()) {
    p.probes = ExplicitProbes{parseProbeIds(a.probes, n, a.particles)};
  } else {
    if (a.perShell > n)
      throw UsageError("--probes-per-shell " + std::to_string(a.perShell) + " is more than the " + std::to_string(n) +
                       " particles of " + a.particles);
    p.probes = ShellProbes{a.perShell};
  }
  if (mpi.on()) {
    try {
      (void)ShareLayout::of(n, mpi.size());
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  Study study(p);
  study.setParticles(std::move(x));
  MpiCollective share(mpi);
  if (mpi.on()) study.setShare(&share);
  // Every output is opened first (an unwritable path fails before any work, on every rank: rank 0 opens
  // them); none is renamed into place unless the whole sweep succeeds.
  std::unique_ptr<AtomicOutput> out, opt, cross;
  std::exception_ptr error;
  if (writer) {
    try {
      out = std::make_unique<AtomicOutput>(a.out);
      if (!a.optima.empty()) opt = std::make_unique<AtomicOutput>(a.optima);
      if (!a.crossings.empty()) cross = std::make_unique<AtomicOutput>(a.crossings);
    } catch (...) {
      error = std::current_exception();
    }
  }
  if (mpi.anyFailed(error != nullptr)) {
    if (error) std::rethrow_exception(error);
    throw OutputError("rank 0 could not open the outputs");
  }

  // The grid is planned in O(N) memory; the study holds the estimate to the limit before anything large
  // exists (MemoryRefused: exit 2). Shared among ranks, each holds about 1/K of it.
  const RunOptions run = a.run;
  const MemoryLimit limit = run.limit();  // a bad --memory-limit is refused here, before any work
  study.setControl(WorkControl{{}, meter.sink()});
  study.setMemoryLimit([run] { return run.limit(); });
  const SweepCost cost = study.cost();
  if (cost.seconds() > kLongWorkSeconds)
    meter.note("estimate " + describeCost(cost) + (mpi.size() > 1 ? " on one process" : "") + " (" +
               formatBytes(limit.bytes) + " available: " + limit.source + ")");
  if (mpi.on()) {
    // A share holds its rows of the tables and its neighbour entries, about (N/K + probes)/N of the
    // arrays, with the positions and a transient of its own; the ranks on one node share its memory.
    // (One process's study checks its estimate itself, before its first large stage.)
    const double onNode = mpi.nodeSize();
    const double part = std::min(1.0, (static_cast<double>(n) / mpi.size() + static_cast<double>(cost.probes)) /
                                          static_cast<double>(n));
    const double arrays = static_cast<double>(cost.peakBytes - cost.particleBytes - cost.transientBytes);
    const auto need = static_cast<std::uint64_t>(
        onNode * (arrays * part + static_cast<double>(cost.particleBytes + cost.transientBytes)));
    std::exception_ptr refused;
    try {
      requireMemory("this node's share of the sweep (" + std::to_string(static_cast<int>(onNode)) + " ranks)", need,
                    limit);
    } catch (...) {
      refused = std::current_exception();
    }
    if (mpi.anyFailed(refused != nullptr)) {
      if (refused) std::rethrow_exception(refused);
      throw UsageError("another rank's node has too little memory for its share of this sweep (its message says how much)");
    }
  }
  std::vector<PlannedStage> plan;
  for (const StageCost& st : cost.stages) plan.push_back({st.stage, st.seconds});
  meter.plan(std::move(plan));
  // Shared, a rank that fails inside the sweep would leave the others waiting in a collective: it ends them all.
  const auto& [curves, optima] = [&]() -> std::pair<const std::vector<ProbeCurves>&, const std::vector<ProbeOptima>&> {
    try {
      return {study.curves(), study.optima()};
    } catch (...) {
      if (mpi.size() <= 1) throw;
      // The message main would give, then every rank ends.
      mpi.abort(reportError(std::current_exception(), "sphx (rank " + std::to_string(mpi.rank()) + ")"));
    }
  }();
  const HGrid& grid = study.grid();
  const ProbeSet& probes = study.probes();
  if (mpi.on()) {
    const SharedSweep& r = study.sharedRun();
    char times[160];
    std::snprintf(times, sizeof times, "densities %.2f s, neighbourhoods %.2f s, curves %.2f s, optima %.2f s",
                  r.densitySeconds, r.neighbourSeconds, r.curveSeconds, r.optimaSeconds);
    meter.note("shared among " + std::to_string(mpi.size()) + " ranks; rank 0 holds " + std::to_string(r.rows) +
               " table rows and " + std::to_string(r.entries) + " neighbour entries, " + times + "; " +
               std::to_string(share.calls()) + " exchanges, sent " +
               formatBytes(static_cast<std::uint64_t>(share.bytesSent())) + ", received " +
               formatBytes(static_cast<std::uint64_t>(share.bytesReceived())));
  }
  if (!writer) return;

  std::ostream& os = out->stream();
  os << "id,shell,h,n_ngb,E_r,E_mod,E_dir,cos_theta,flags\n";
  for (std::size_t q = 0; q < curves.size(); ++q) {
    const ErrorCurve& c = curves[q].curve;
    for (std::size_t k = 0; k < c.computed; ++k) {
      os << probes.ids[q] << ',' << probes.shell[q] << ',' << formatNumber(grid.h(k)) << ',' << c.nNgb[k];
      for (const double v : {c.eR[k], c.eMod[k], c.eDir[k], c.cosTheta[k]}) os << ',' << formatNumber(v);
      os << ',' << errorFlagNames(c.flags[k]) << '\n';
    }
  }
  if (opt) {
    std::ostream& o = opt->stream();
    o << optimaHeader() << '\n';
    for (std::size_t q = 0; q < optima.size(); ++q) {
      writeOptimaRow(o, study, q);
      o << '\n';
    }
  }
  if (cross) {
    std::ostream& o = cross->stream();
    o << "id,h,n_ngb,E_r,E_dir\n";
    for (std::size_t q = 0; q < optima.size(); ++q)
      for (const Crossing& c : optima[q].crossings)
        o << probes.ids[q] << ',' << formatNumber(c.h) << ',' << c.nNgb << ',' << formatNumber(c.eR) << ','
          << formatNumber(c.eDir) << '\n';
  }
  meter.finish();
  out->commit();
  if (opt) opt->commit();
  if (cross) cross->commit();
}
}  // namespace

void addSweepCommand(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "errors E_r, E_mod, E_dir and N_n against one h shared by all particles, and the optimal h per probe "
               "(under mpirun -np K, one sample shared by the ranks: the same bytes for any K)");
  cmd->add_option("--particles", args->particles, "input CSV with a header and columns x,y,z")->required();
  cmd->add_option("--rc", args->rc, "Plummer radius r_c (exact field and shells)")->required()->transform(positiveReal());
  cmd->add_option("--gamma", args->gamma, "polytropic exponent (5/3 is accepted)")->required()->transform(positiveReal());
  cmd->add_option("--mass", args->mass, "total mass M")->transform(positiveReal())->capture_default_str();
  auto* shells = cmd->add_option("--probes-per-shell", args->perShell,
                                 "probes nearest to each shell r/r_c = 0, 1, 2 (the paper: 30)")
                     ->check(CLI::PositiveNumber)
                     ->capture_default_str();
  auto* ids = cmd->add_option("--probes", args->probes, "instead: comma-separated 0-based particle ids");
  shells->excludes(ids);
  cmd->add_option("--h-values", args->hValues,
                  "log-spaced h values from below the first neighbour to ~50 % of N (the curves go on at the same "
                  "spacing until E_r provably cannot fall lower)")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "curves CSV: one row per (probe, h)")->required();
  cmd->add_option("--optima", args->optima, "optima CSV: one row per probe");
  cmd->add_option("--crossings", args->crossings,
                  "CSV of every crossing |a| = |e| (E_mod = 0) of each probe: id,h,n_ngb,E_r,E_dir");
  addOptimumOptions(*cmd, args->window, args->emodChoice);
  addKernelOption(*cmd, args->kernel);
  addRunOptions(*cmd, args->run);
  cmd->callback([args] { runSweep(*args); });
}

}  // namespace sphx::cli
