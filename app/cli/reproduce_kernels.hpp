#pragma once
// The report's kernel section (issue 14): for each kernel, the E_r-optimal h of the shell probes (the
// minimum E_r and N_n there, per shell, over the seeds), and fixed-count single kernels of every kernel,
// timed over the whole field, with their median E_r at the shell probes: whether Dehnen & Aly's ordering of
// the kernels at a fixed N_n shows up in the force error, and which kernel and N_n err least at a cost.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "reproduce_claims.hpp"
#include "report.hpp"

namespace sphx::cli {

struct KernelOptimum {
  KernelKind kernel = KernelKind::M4;
  // [shell][seed]: the median over the shell's probes of the minimum E_r, and of N_n there in % of N
  std::array<std::vector<double>, 3> minEr, neighbourPct;
};

struct KernelCost {
  KernelKind kernel = KernelKind::M4;
  std::size_t neighbours = 0;  // the fixed count N_n (ζh midway between the N_n-th and next neighbour)
  double medianS = 0.0;        // the whole field's run time, median of the repeats
  std::uint64_t pairs = 0;
  double eRMedian = 0.0;       // over every shell probe
};

struct KernelComparison {
  std::vector<KernelOptimum> optima;  // one per kernel, in kKernelKinds order
  std::vector<KernelCost> costs;      // seed = seeds.front(), r_c = rcs.front()
  std::string ordering;   // at each N_n the kernels by median E_r, and where the higher orders come first
  std::string front;      // the (time, E_r) front, and the least E_r within M4's cost at 64 neighbours
};

// `progress(what)` before each unit; `interrupted()` is polled between units (throws "interrupted").
KernelComparison measureKernels(const ClaimsConfig& cfg, const std::function<void(const std::string&)>& progress,
                                const std::function<bool()>& interrupted);
void addKernelSection(Report& report, const KernelComparison& k);
std::string kernelsCsv(const KernelComparison& k);  // one row per (kernel, shell) and per (kernel, N_n)

}  // namespace sphx::cli
