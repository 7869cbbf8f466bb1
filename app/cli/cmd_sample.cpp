// sphx sample: Plummer positions, eq. (13), to a CSV with the header x,y,z.
#include <iostream>
#include <memory>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "options.hpp"
#include "sphx/sampler.hpp"

namespace sphx::cli {

namespace {
struct SampleArgs {
  long long n = 0;
  std::uint64_t seed = 1;
  ModelOptions model;
  std::string out;
};

void runSample(const SampleArgs& a) {
  const PlummerModel model = a.model.model();
  AtomicOutput out(a.out);
  const Positions p = samplePlummer(model, static_cast<std::size_t>(a.n), a.seed);
  std::ostream& os = out.stream();
  os << "x,y,z\n";
  for (Eigen::Index i = 0; i < p.cols(); ++i)
    os << formatNumber(p(0, i)) << ',' << formatNumber(p(1, i)) << ',' << formatNumber(p(2, i)) << '\n';
  out.commit();
  std::cout << "wrote " << a.n << " particles (Plummer r_c = " << a.model.rc << ", seed " << a.seed
            << ", mass M/N = " << a.model.mass / static_cast<double>(a.n) << " each) to " << a.out << '\n';
}
}  // namespace

void addSampleCommand(CLI::App& app) {
  auto args = std::make_shared<SampleArgs>();
  CLI::App* cmd = app.add_subcommand("sample", "sample N particles from a Plummer sphere, eq. (13)");
  cmd->add_option("--N", args->n, "number of particles")
      ->required()
      ->check(CLI::Range(1LL, 100000000LL).description("1 <= N <= 1e8"));
  cmd->add_option("--seed", args->seed, "random seed; the same seed gives bit-identical particles")
      ->capture_default_str();
  addModelOptions(*cmd, args->model, true);
  cmd->add_option("--out", args->out, "output CSV (header x,y,z)")->required();
  cmd->callback([args] { runSample(*args); });
}

}  // namespace sphx::cli
