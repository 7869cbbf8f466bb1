#pragma once
// The `sphx` subcommands. Each registers itself on the top-level app; its callback does the work and
// throws UsageError (exit 2), InputError or OutputError (exit 1) on bad input.
#include <CLI/CLI.hpp>
#include <exception>
#include <string>

namespace sphx::cli {

void addSampleCommand(CLI::App& app);
void addFieldCommand(CLI::App& app);
void addSummaryCommand(CLI::App& app);
void addSweepCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addReproduceCommand(CLI::App& app);
void addStudyCommand(CLI::App& app);

inline constexpr const char* kDescription =
    "sphx: how well SPH approximates the pressure force grad P/rho on a Plummer sphere (Capuzzo-Dolcetta & Di Lisio)";
// "sphx 0.1.0 (whole-field kernels: avx512)": the version and the instruction set this build runs.
std::string versionText(const std::string& program);
// The whole command line: every subcommand, and --version. sphx and the man page generator build the
// same app, so the man page cannot drift from --help.
void buildApp(CLI::App& app);

// Prints "<who>: error: <what went wrong>" (with advice for a memory refusal or a failed allocation) on
// stderr and returns the exit code: 2 for bad arguments and refused memory, 1 for everything else.
int reportError(const std::exception_ptr& error, const std::string& who = "sphx");

}  // namespace sphx::cli
