#pragma once
// Option parsing shared by the subcommands.
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

#include "sphx/cost.hpp"
#include "sphx/kernel.hpp"
#include "sphx/plummer.hpp"
#include "sphx/sweep.hpp"
#include "sphx/types.hpp"

namespace sphx::cli {

// A command-line value that is wrong in itself (exit code 2, like a parse error).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A failure whose message is on stderr already: exit with `code` and print nothing more (a rank of an MPI
// run says why before the collective that tells the others to stop).
struct ReportedError : std::runtime_error {
  explicit ReportedError(int c) : std::runtime_error("reported"), code(c) {}
  int code;
};

// "1.5", "1e-3" or a fraction "5/3"; nullopt-like failure is reported by throwing UsageError.
double parseReal(const std::string& text);

// A CLI11 validator for a finite number > 0 that also accepts fractions ("5/3"); the option then
// receives the exact double as a round-trip decimal string.
CLI::Validator positiveReal();

// "3,17,42" → {3, 17, 42}. Throws UsageError for anything that is not a list of whole numbers ≥ 0.
IdList parseIdList(const std::string& text);
// --probes for a file of n particles: parseIdList, and every id below n (the message names `source`).
IdList parseProbeIds(const std::string& text, std::size_t n, const std::string& source);

// --nn-window LO:HI and --emod-choice NAME as the core's options; UsageError for a bad window.
OptimumOptions optimumOptions(const std::string& window, const std::string& emodChoice);
// Adds --nn-window and --emod-choice (help, defaults and the choice's names) to a command.
void addOptimumOptions(CLI::App& cmd, std::string& window, std::string& emodChoice);

// --kernel NAME (m4 by default): the check lists the kernels' names for an unknown one (exit 2).
void addKernelOption(CLI::App& cmd, std::string& kernel);
KernelKind kernelOption(const std::string& kernel);  // parseKernel, as a UsageError

// --quiet and --memory-limit, for every command whose work can last.
struct RunOptions {
  bool quiet = false;
  std::string memoryLimit;  // empty: detect
  // The limit to hold estimates to: --memory-limit, else sphx::availableMemory.
  MemoryLimit limit() const;
};
void addRunOptions(CLI::App& cmd, RunOptions& opts);
// sphx::parseByteSize, with a UsageError naming --memory-limit.
std::uint64_t parseBytes(const std::string& text);
// A refusal as the command line says it: the core's message and which options ask for less.
std::string refusalAdvice(const MemoryRefused& e);

// The Plummer model's options, shared by every command that needs one.
struct ModelOptions {
  double rc = 0.25;
  double mass = 1.0;
  double truncation = 0.0;  // 0: none, as in the paper

  PlummerModel model() const {
    return PlummerModel(rc, mass, truncation > 0.0 ? truncation : PlummerModel::kNoTruncation);
  }
};
// Adds --rc (required unless rcDefault), --mass and --truncation.
void addModelOptions(CLI::App& cmd, ModelOptions& opts, bool rcRequired);

}  // namespace sphx::cli
