#pragma once
#include <string>
#include <vector>

/// The liftopt commands, one function each; main.cpp only parses the command line. Each returns the exit status
/// and throws core::InputError for what the user can fix (exit 2) or core::RunError for a run gone wrong (exit 3).
namespace liftopt::app {

struct GeometryOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string stl_path;            ///< empty: no STL
  bool stl_ascii = true;
  double chord_tolerance_m = 2e-4; ///< STL tessellation of the shell and arcs
};
int run_geometry(const GeometryOptions& o);

}  // namespace liftopt::app
