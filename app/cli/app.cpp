#include "commands.hpp"
#include "sphx/field_engine.hpp"

namespace sphx::cli {

std::string versionText(const std::string& program) {
  return program + " " + SPHX_VERSION + " (whole-field kernels: " + wholeFieldIsa() + ")";
}

void buildApp(CLI::App& app) {
  app.require_subcommand(1);
  app.set_version_flag("--version", versionText("sphx"));
  addSampleCommand(app);
  addFieldCommand(app);
  addSummaryCommand(app);
  addSweepCommand(app);
  addBenchCommand(app);
  addRenderCommand(app);
  addReproduceCommand(app);
  addStudyCommand(app);
}

}  // namespace sphx::cli
