// geoflow: multi-camera visual-inertial SLAM, command-line entry point.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "app/commands.h"
#include "common/error.h"

int main(int argc, char** argv) {
  CLI::App app{"geoflow: multi-camera visual-inertial SLAM (GeoFlow-SLAM++)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "geoflow 0.1.0");
  geoflow::app::add_eval_command(app);
  geoflow::app::add_simulate_command(app);
  geoflow::app::add_vocab_command(app);
  geoflow::app::add_run_command(app);
  geoflow::app::add_localize_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 1 like any other bad input
    // (CLI11's own codes 100-120 are not documented).
    return app.exit(e) == 0 ? 0 : 1;
  } catch (const geoflow::Error& e) {
    std::fprintf(stderr, "geoflow: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "geoflow: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
