// liftopt: finds the best lifter design for a tumbling ball mill. This file only parses the command line.
#include <CLI/CLI.hpp>
#include <iostream>

#include "app/commands.hpp"
#include "core/error.hpp"

namespace {

/// Exit statuses: 0 ok, 2 input the user can fix, 3 a run that went numerically wrong, 4 an internal error.
constexpr int exit_input_error = 2;
constexpr int exit_run_error = 3;
constexpr int exit_internal_error = 4;

void add_set_option(CLI::App* cmd, std::vector<std::string>& overrides) {
  cmd->add_option("--set", overrides, "override a config key, e.g. --set lifters.count=8 (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace liftopt;
  CLI::App app{"liftopt: finds the best lifter design for a tumbling ball mill (DEM + Bayesian optimization)"};
  app.set_version_flag("--version", std::string(LIFTOPT_VERSION));
  app.require_subcommand(1);

  app::GeometryOptions geo;
  CLI::App* geometry = app.add_subcommand("geometry", "check a lifter layout, print its areas, masses and angles, export STL");
  geometry->add_option("config", geo.config, "mill configuration (TOML)")->required();
  add_set_option(geometry, geo.overrides);
  geometry->add_option("--stl", geo.stl_path, "write shell + lifters + lids as a watertight STL (metres)");
  geometry->add_flag("!--binary", geo.stl_ascii, "write binary STL instead of ASCII");
  geometry->add_option("--chord-tolerance", geo.chord_tolerance_m, "largest distance of the STL facets from the true surface [m]")
      ->check(CLI::PositiveNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return exit_input_error;
  }

  try {
    if (*geometry) return app::run_geometry(geo);
  } catch (const core::InputError& e) {
    for (const auto& p : e.problems()) std::cerr << "liftopt: error: " << p << '\n';
    return exit_input_error;
  } catch (const core::RunError& e) {
    std::cerr << "liftopt: run failed: " << e.what() << '\n';
    return exit_run_error;
  } catch (const std::exception& e) {
    std::cerr << "liftopt: internal error: " << e.what() << '\n';
    return exit_internal_error;
  }
  return exit_internal_error;
}
