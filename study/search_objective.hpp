#pragma once
#include <string>

/// An objective of a search as the archive names it and as people read it, for every command and program that
/// reads or writes a search archive.
namespace liftopt::study {

/// An objective of a search as the archive names it ("net_power:min") and as people read it.
struct SearchObjective {
  std::string name;
  bool maximize = false;
  std::string unit;  ///< "" for a name this liftopt does not know (an archive of another version)
  std::string archive_name() const { return name + (maximize ? ":max" : ":min"); }
  std::string label() const { return name + " [" + unit + "] (" + (maximize ? "max" : "min") + ")"; }
  /// The reported value from the minimised one the search sees.
  double reported(double minimised) const { return maximize ? -minimised : minimised; }
};

/// "net_power:min" -> {net_power, minimised, W}.
SearchObjective objective_from_archive_name(const std::string& archive_name);

}  // namespace liftopt::study
