#include <iomanip>
#include <iostream>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "core/error.hpp"

namespace liftopt::app {

int run_geometry(const GeometryOptions& o) {
  const Config config = load_config(o.config, o.overrides);
  for (const auto& w : config.warnings) std::cerr << "liftopt: " << w << '\n';
  std::cout << "liftopt geometry " << config.path << "\n";
  return 0;
}

}  // namespace liftopt::app
