#pragma once
#include <string>

#include "objectives/grinding/grinding.hpp"

/// The grinding model's pictures (PNG or SVG by the extension).
namespace liftopt::app {

/// "Batch grind of the ore" or "Continuous grind (perfectly mixed) of the ore", for the pictures' titles.
inline std::string grind_title(const objectives::grinding::GrindingFigures& g) {
  return g.window.continuous ? "Continuous grind (perfectly mixed) of the ore" : "Batch grind of the ore";
}

/// Cumulative passing (%) against size (log axis) of the feed and of the grind at its report times (a continuous
/// mill's steady products at its report residence times).
void write_grinding_passing_plot(const std::string& path, const objectives::grinding::GrindingFigures& g, const std::string& title);

/// Specific breakage rate S_i (1/min, log) against the class's representative size (log), with the batches' spread.
void write_breakage_rate_plot(const std::string& path, const objectives::grinding::GrindingFigures& g, const std::string& title);

}  // namespace liftopt::app
