#pragma once
#include <string>
#include <vector>

/// Pictures drawn with cairo (a Debian library; no hand-written image encoders). cairo stays inside plot.cpp.
namespace liftopt::app {

/// Points of a search in objective space, with the Pareto front highlighted.
struct ScatterData {
  std::string title;
  std::vector<std::string> axis_labels;       ///< one per objective, with its unit and direction
  std::vector<std::vector<double>> points;    ///< one row per design, one column per objective (as reported)
  std::vector<bool> on_front;                 ///< per row
};

/// Writes the 2D front, or a matrix of pairwise scatter plots for 3 or more objectives, to `path` (.png or
/// .svg, chosen by the extension). Atomic: drawn to a temporary file, then renamed. Throws core::InputError for
/// an unknown extension or an unwritable path.
void write_scatter_plot(const std::string& path, const ScatterData& data);

}  // namespace liftopt::app
