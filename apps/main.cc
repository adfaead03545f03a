// trms: the command-line toolkit. Thin: each subcommand parses its flags and
// calls the libraries; errors from bad input become one line on stderr and a
// non-zero exit code.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "cli_util.h"
#include "commands.h"
#include "trms/errors.h"
#include "trms/solver_logging.h"

int main(int argc, char** argv) {
  trms::QuietSolverLogging();
  CLI::App app{
      "trms: identification, adaptive receding-horizon LQR, tuning and validation for the\n"
      "Twin Rotor MIMO System. Run 'trms <command> --help' for a command's options."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "trms 0.1.0");
  trms::app::CommandRegistry registry;
  trms::app::RegisterAllCommands(app, registry);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version exit 0; every usage error exits 2 (CLI11's own codes vary).
    return app.exit(e) == 0 ? trms::app::kExitOk : trms::app::kExitError;
  }
  try {
    return registry.Run();
  } catch (const trms::InputError& e) {
    std::fprintf(stderr, "trms: error: %s\n", trms::app::ErrorMessage(e).c_str());
    return trms::app::kExitError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trms: error: %s\n", trms::app::ErrorMessage(e).c_str());
    return trms::app::kExitError;
  }
}
