#pragma once
// The `sphx` subcommands. Each registers itself on the top-level app; its callback does the work and
// throws UsageError (exit 2), InputError or OutputError (exit 1) on bad input.
#include <CLI/CLI.hpp>

namespace sphx::cli {

void addSampleCommand(CLI::App& app);
void addFieldCommand(CLI::App& app);
void addSummaryCommand(CLI::App& app);
void addSweepCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addReproduceCommand(CLI::App& app);

}  // namespace sphx::cli
