#pragma once
// The paper's quantitative claims, measured over several seeds, each with a verdict. Used by
// `sphx reproduce` for claims.csv and the report's claims table.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "workbench.hpp"

#include "sphx/sweep.hpp"

namespace sphx::cli {

struct ClaimsConfig {
  std::size_t n = 10000;
  std::vector<std::uint64_t> seeds = {1, 2, 3, 4, 5};
  std::vector<double> rcs = {0.25, 0.5, 1.0};
  double gamma = 5.0 / 3.0;
  std::size_t perShell = 30;
  std::size_t hValues = 200;
  int repeat = 3;  // timed repetitions of each whole-field run
  // The kernel of the figures' studies, of every claim (Sect. 4's integrals and estimates included) and of
  // the stiff cases.
  KernelKind kernel = KernelKind::M4;
  OptimumOptions optimum;  // the window of the optima and the E_mod choice the figures and claims use
};

struct Claim {
  std::string id;
  std::string claim;     // the paper's words, with the section or figure
  std::string measured;  // the value of this run, with its spread over the seeds
  std::string verdict;   // "confirmed" or "deviates: …"
  std::string definition;  // the optimum it rests on: its window and, for h_opt(E_mod), which crossing
};

// The error and cost of each whole-field method on one seed's sample (for the report's table).
struct MethodCost {
  std::string method;
  double neighbourPercent = 0.0, ratio = 0.0;
  double medianS = 0.0;
  std::uint64_t pairs = 0;
  double eRMedian = 0.0, eRP90 = 0.0, eDirMedian = 0.0, eDirP90 = 0.0, eModMedian = 0.0, eModP90 = 0.0;
};

struct ClaimsResult {
  std::vector<Claim> claims;
  std::vector<MethodCost> costs;  // seed = seeds.front()
  std::size_t threads = 1;
};

inline constexpr std::array<const char*, 3> kShell = {"inner", "middle", "outer"};
// v to `digits` significant digits.
std::string num(double v, int digits = 3);
// "m (lo–hi)": the median over seeds of a per-seed value, with its range.
std::string spread(const std::vector<double>& perSeed, double scale = 1.0, const char* unit = "");

// `progress(step, total, what)` is called before each unit of work; `interrupted()` is polled between
// units and makes the function throw std::runtime_error("interrupted"). The studies and the workbench
// report to `control` (their stages, the memory refusal, a cancel inside a stage).
ClaimsResult measureClaims(const ClaimsConfig& config, const std::function<void(int, int, const std::string&)>& progress,
                           const std::function<bool()>& interrupted, const scenes::Control& control = {});

}  // namespace sphx::cli
