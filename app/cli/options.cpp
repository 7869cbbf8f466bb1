#include "options.hpp"

#include <omp.h>


#include <charconv>
#include <cmath>

#include "csv.hpp"

namespace sphx::cli {

namespace {
bool parseDecimal(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [end, err] = std::from_chars(s.data(), s.data() + s.size(), v);
  return err == std::errc() && end == s.data() + s.size();
}
}  // namespace

double parseReal(const std::string& text) {
  const auto slash = text.find('/');
  double v = 0.0;
  if (slash == std::string::npos) {
    if (!parseDecimal(text, v)) throw UsageError("'" + text + "' is not a number");
  } else {
    double num = 0.0;
    double den = 0.0;
    if (!parseDecimal(std::string_view(text).substr(0, slash), num) ||
        !parseDecimal(std::string_view(text).substr(slash + 1), den))
      throw UsageError("'" + text + "' is not a number or a fraction like 5/3");
    if (den == 0.0) throw UsageError("'" + text + "' divides by zero");
    v = num / den;
  }
  if (!std::isfinite(v)) throw UsageError("'" + text + "' is not a finite number");
  return v;
}

CLI::Validator positiveReal() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        try {
          const double v = parseReal(value);
          if (!(v > 0.0)) return "must be > 0, got " + value;
          value = formatNumber(v);
          return {};
        } catch (const UsageError& e) {
          return e.what();
        }
      },
      "NUMBER>0", "positiveReal");
}

IdList parseIdList(const std::string& text) {
  IdList ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = std::string_view(text).substr(start, comma - start);
    unsigned long long v = 0;
    const auto [end, err] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || err != std::errc() || end != item.data() + item.size())
      throw UsageError("--probes: '" + std::string(item) + "' is not a particle id (ids are whole numbers >= 0, "
                       "separated by commas)");
    if (v > 0xffffffffULL) throw UsageError("--probes: particle id " + std::string(item) + " is too large");
    ids.push_back(static_cast<ParticleId>(v));
    start = comma + 1;
  }
  return ids;
}

IdList parseProbeIds(const std::string& text, std::size_t n, const std::string& source) {
  IdList ids = parseIdList(text);
  for (const ParticleId id : ids)
    if (id >= n)
      throw UsageError("--probes: particle id " + std::to_string(id) + " is out of range: " + source + " has " +
                       std::to_string(n) + " particles (ids 0.." + std::to_string(n - 1) + ")");
  return ids;
}

OptimumOptions optimumOptions(const std::string& window, const std::string& emodChoice) {
  OptimumOptions o;
  try {
    o.window = parseNeighbourWindow(window);
    o.modulus = parseModulusChoice(emodChoice);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return o;
}

void addOptimumOptions(CLI::App& cmd, std::string& window, std::string& emodChoice) {
  cmd.add_option("--nn-window", window,
                 "take the optima over the h whose neighbour count lies in LO:HI % of N (the global optimum is "
                 "still reported, and flagged outside_window when it lies outside)")
      ->default_str(window.empty() ? "0:100" : window);
  cmd.add_option("--emod-choice", emodChoice,
                 "which crossing |a| = |e| is the E_mod-optimal h: nearest-er (nearest in ln h to the E_r optimum), "
                 "lowest-er (lowest E_r among the crossings) or smallest-h (the first)")
      ->check(CLI::IsMember({"nearest-er", "lowest-er", "smallest-h"}))
      ->default_str(emodChoice.empty() ? "nearest-er" : emodChoice);
}

void addKernelOption(CLI::App& cmd, std::string& kernel) {
  if (kernel.empty()) kernel = kernelName(KernelKind::M4);
  cmd.add_option("--kernel", kernel,
                 "smoothing kernel: m4 (the paper's cubic spline, support 2h), m5 (quartic, 2.5h), m6 (quintic, 3h), "
                 "wendland-c2, wendland-c4 or wendland-c6 (support 2h); N_n counts the neighbours inside the support")
      ->check(CLI::Validator(
          [](const std::string& name) {
            try {
              (void)parseKernel(name);
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "KERNEL"))
      ->capture_default_str();
}

KernelKind kernelOption(const std::string& kernel) {
  try {
    return parseKernel(kernel);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

void addModelOptions(CLI::App& cmd, ModelOptions& opts, bool rcRequired) {
  auto* rc = cmd.add_option("--rc", opts.rc, "Plummer radius r_c of eq. (12)")->transform(positiveReal());
  if (rcRequired) rc->required(); else rc->capture_default_str();
  cmd.add_option("--mass", opts.mass, "total mass M; each particle has M/N")
      ->transform(positiveReal())
      ->capture_default_str();
  cmd.add_option("--truncation", opts.truncation,
                 "truncation radius r_t of the sphere (default: none, as in the paper)")
      ->transform(positiveReal());
}

std::uint64_t parseBytes(const std::string& text) {
  try {
    return parseByteSize(text);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--memory-limit: ") + e.what());
  }
}

MemoryLimit RunOptions::limit() const {
  if (!memoryLimit.empty()) return {parseBytes(memoryLimit), "--memory-limit"};
  return availableMemory(omp_get_max_threads());
}

void addRunOptions(CLI::App& cmd, RunOptions& opts) {
  cmd.add_flag("--quiet", opts.quiet, "no progress or estimate on stderr");
  cmd.add_option("--memory-limit", opts.memoryLimit,
                 "refuse work whose estimated memory exceeds this (bytes; k, M, G or KiB, MiB, GiB accepted); "
                 "default: the memory available (MemAvailable, cgroup and ulimit limits)");
}

std::string refusalAdvice(const MemoryRefused& e) {
  return std::string(e.what()) + "; ask for less: fewer --h-values, fewer probes (--probes-per-shell, --per-shell) "
         "or fewer particles, or raise --memory-limit if the memory is really there";
}

}  // namespace sphx::cli
