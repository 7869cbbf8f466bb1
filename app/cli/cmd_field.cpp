// sphx field: the SPH ∇P/ρ of eq. (3) at the particles of a CSV, against the exact field, with the
// errors of eqs. (9)-(11).
#include <iostream>
#include <memory>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"

namespace sphx::cli {

namespace {
struct FieldArgs {
  std::string particles;
  ModelOptions model;
  double gamma = 0.0;
  double h = 0.0;
  std::size_t neighbours = 0;
  double eta = 0.0;
  std::string probes;
  std::string out;
  std::string kernel;
  bool quiet = false;
};

void runField(const FieldArgs& a) {
  const PlummerModel model = a.model.model();
  const Polytrope eos{a.gamma};
  ProgressMeter meter("sphx field", a.quiet);
  const ParticleSet particles = ParticleSet::equalMass(readParticlesCsv(a.particles, meter.sink()), a.model.mass);
  const std::size_t n = particles.size();
  const SmoothingRule rule = a.eta > 0.0          ? SmoothingRule{EtaRule{a.eta}}
                             : a.neighbours > 0 ? SmoothingRule{FixedNeighbours{a.neighbours}}
                                                : SmoothingRule{UniformH{a.h}};
  const KernelKind kernel = kernelOption(a.kernel);
  try {
    checkSmoothingRule(rule, n, kernel);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(e.what()) + " (" + a.particles + " has " + std::to_string(n) + " particles)");
  }
  const IdList probes = a.probes.empty() ? allParticles(n) : parseProbeIds(a.probes, n, a.particles);

  AtomicOutput out(a.out);
  const ProgressSink sink = meter.sink();
  const FieldEstimate f = sphPressureField(particles, eos, rule, probes, kernel, WorkControl{{}, sink});
  std::ostream& os = out.stream();
  os << "id,x,y,z,r,h,n_ngb,rho,rho_exact,gx,gy,gz,ex,ey,ez,E_r,E_mod,E_dir,cos_theta,flags\n";
  for (std::size_t k = 0; k < probes.size(); ++k) {
    if (sink && k % 16384 == 0) sink("writing", static_cast<double>(k) / static_cast<double>(probes.size()));
    const Vec3 x = particles.positions().col(probes[k]);
    const Vec3 g = f.field.col(static_cast<Eigen::Index>(k));
    const Vec3 e = exactPressureField(model, eos, x);
    const ErrorTerms t = decomposeError(e, g);
    os << probes[k];
    for (const double v : {x.x(), x.y(), x.z(), x.norm(), f.h[k]}) os << ',' << formatNumber(v);
    os << ',' << f.neighbours[k];
    for (const double v : {f.rho[k], model.density(x.norm()), g.x(), g.y(), g.z(), e.x(), e.y(), e.z(), t.eR,
                           t.eMod, t.eDir, t.cosTheta})
      os << ',' << formatNumber(v);
    os << ',' << errorFlagNames(t.flags) << '\n';
  }
  meter.finish();
  out.commit();
}
}  // namespace

void addFieldCommand(CLI::App& app) {
  auto args = std::make_shared<FieldArgs>();
  CLI::App* cmd = app.add_subcommand(
      "field", "SPH pressure field (grad P)/rho, eq. (3), against the exact field, with errors eqs. (9)-(11)");
  cmd->add_option("--particles", args->particles, "input CSV with a header and columns x,y,z")->required();
  addModelOptions(*cmd, args->model, true);
  cmd->add_option("--gamma", args->gamma, "polytropic exponent of P = K rho^gamma (K = 1); 5/3 is accepted")
      ->required()
      ->transform(positiveReal());
  auto* h = cmd->add_option("--h", args->h, "one kernel size h for every particle")->transform(positiveReal());
  auto* nn = cmd->add_option("--neighbours", args->neighbours,
                             "instead of --h: per-particle h with this many neighbours within the support (2h for m4; "
                             "usual SPH)")
                 ->check(CLI::PositiveNumber);
  auto* eta = cmd->add_option("--eta", args->eta,
                              "instead of --h: the eta rule h = eta (m/rho)^(1/3), rho of eq. (4) at h itself "
                              "(GADGET, SWIFT, Phantom; 1.2 is usual)")
                  ->transform(positiveReal());
  h->excludes(nn);
  eta->excludes(h);
  eta->excludes(nn);
  addKernelOption(*cmd, args->kernel);
  cmd->add_option("--probes", args->probes, "comma-separated 0-based particle ids (default: every particle)");
  cmd->add_option("--out", args->out, "output CSV, one row per probe")->required();
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args, h, nn, eta] {
    if (h->count() == 0 && nn->count() == 0 && eta->count() == 0)
      throw UsageError("field: give --h H, --neighbours N or --eta ETA");
    runField(*args);
  });
}

}  // namespace sphx::cli
