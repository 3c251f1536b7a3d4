#pragma once
#include <string>
#include <vector>

#include "geometry/profiles.hpp"

namespace liftopt::geometry {

/// How bad a finding is: an error rejects the design, a warning is legal but suspicious.
enum class Severity { error, warning };

/// One violated rule: a stable rule name (for tests, logs and the optimizer's failure records) and a message
/// naming the values involved.
struct Finding {
  Severity severity = Severity::error;
  std::string rule;  ///< e.g. `lifters_overlap`, `lifter_too_tall`, `gap_smaller_than_ball`
  std::string message;
};

/// The outcome of a validity check; valid() when it holds no error.
struct Verdict {
  std::vector<Finding> findings;
  bool valid() const {
    for (const auto& f : findings)
      if (f.severity == Severity::error) return false;
    return true;
  }
  bool has(std::string_view rule) const {
    for (const auto& f : findings)
      if (f.rule == rule) return true;
    return false;
  }
};

/// Limits a layout is checked against.
struct ValidityLimits {
  double max_ball_diameter_m = 0;     ///< largest ball in the charge; 0 = unknown (skips the ball rules)
  double max_height_fraction = 0.25;  ///< a lifter may rise at most this fraction of the shell radius
  /// Each row's own height limit, in MillGeometry::lifter_rows order (a row without an entry: max_height_fraction).
  std::vector<double> row_max_height_fraction;
  int max_lifter_count = 200;
};

/// Every rule a mill geometry breaks. Rules (errors unless marked): `mill_dimension`, `limits_invalid`,
/// `count_out_of_range`, `degenerate_dimension` (one per profile problem; a drawn polyline's problems carry their own
/// rule: `polyline_too_few_vertices`, `polyline_repeated_vertex`, `outline_self_intersects`, `polyline_off_shell`, ...),
/// `density_negative`,
/// `first_angle_invalid`, `helical_pitch_invalid`, `helical_pitch_too_short` (warning),
/// `helical_periodic_mismatch` (warning), `lifter_too_tall`,
/// `lifter_exposed_in_pieces`, `lifters_overlap` (exact CGAL polygon intersection),
/// `ball_diameter_invalid`, `gap_smaller_than_ball` (warning), `ball_too_large` (warning). Each row is checked on
/// its own (its messages name it: lifters.NAME.count, row 'NAME'), and the rows against each other:
/// `lifter_rows_overlap` (two lifters of different rows meet, exact), `lifter_rows_pitch_mismatch` (rows of
/// different helical pitch cross along the mill), `gap_smaller_than_ball` over all neighbours, naming the rows.
Verdict check_validity(const MillGeometry& mill, const ValidityLimits& limits = {});

}  // namespace liftopt::geometry
