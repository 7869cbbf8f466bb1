// sphx: the command-line front end over sphx_core.
#include <CLI/CLI.hpp>
#include <iostream>
#include <new>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "options.hpp"

int main(int argc, char** argv) {
  CLI::App app{sphx::cli::kDescription, "sphx"};
  sphx::cli::buildApp(app);
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::cerr << "sphx: error: unknown subcommand '" << argv[1] << "' (expected sample, field, sweep, summary, bench, render or reproduce; see sphx --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "sphx: error: " << e.what() << " (see sphx --help)\n";
    return 2;
  } catch (...) {
    return sphx::cli::reportError(std::current_exception());
  }
  return 0;
}
