#include "commands.hpp"
#include "sphx/field_engine.hpp"

#include <exception>
#include <iostream>
#include <new>

#include "options.hpp"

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

int reportError(const std::exception_ptr& error, const std::string& who) {
  try {
    std::rethrow_exception(error);
  } catch (const ReportedError& e) {
    return e.code;
  } catch (const UsageError& e) {
    std::cerr << who << ": error: " << e.what() << '\n';
    return 2;
  } catch (const MemoryRefused& e) {
    std::cerr << who << ": error: " << refusalAdvice(e) << '\n';
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << who << ": error: out of memory: an allocation failed, so the work needs more memory than this "
                        "machine (or its cgroup or ulimit) gives; nothing was written; ask for less (fewer --h-values, "
                        "probes or particles)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << who << ": error: " << e.what() << '\n';
    return 1;
  } catch (...) {
    std::cerr << who << ": error: an unknown failure\n";
    return 1;
  }
}

}  // namespace sphx::cli
