#pragma once
#include <string>
#include <vector>

#include "geometry/profiles.hpp"

namespace liftopt::geometry {

/// The figures of one lifter row (one lifter of it, and the row's totals). All SI.
struct LifterRowProperties {
  std::string name;                 ///< LifterLayout::shown_name()
  int count = 0;
  double lifter_height_m = 0, lifter_width_m = 0;
  double profile_area_m2 = 0, exposed_area_m2 = 0, exposed_perimeter_m = 0;  ///< of one lifter, as below
  double mass_per_lifter_kg = 0;
  double row_mass_kg = 0;           ///< all lifters of the row over the mill length
  double leading_face_angle_rad = 0, trailing_face_angle_rad = 0;
  double footprint_angle_rad = 0;
};

/// Areas, masses and shape figures of a lifter layout (what `liftopt geometry` prints). All SI. With several
/// rows, the per-lifter figures (height to footprint angle) are the first row's with lifters (`rows` has each
/// row's), the totals (area ratio, open area and volume, masses per length and in all) sum over the rows, and the
/// gaps are the narrowest between neighbouring lifters of any rows.
struct MillProperties {
  double lifter_height_m = 0;       ///< profile height above its base line
  double lifter_width_m = 0;        ///< base width
  double profile_area_m2 = 0;       ///< whole cross-section of one lifter, including the sliver buried in the shell
  double exposed_area_m2 = 0;       ///< one lifter's cross-section inside the shell circle (exact)
  double lifter_area_ratio = 0;     ///< all lifters' exposed area / (pi R^2) (seed 002's lifter area ratio)
  double exposed_perimeter_m = 0;   ///< length of one lifter's section boundary above the shell (its wetted faces)
  double open_area_m2 = 0;          ///< pi R^2 minus all lifters' exposed area: the cross-section a ball can use
  double open_volume_m3 = 0;        ///< open_area_m2 * length (exact for helical bars too, see mass_per_lifter_kg)
  /// density * exposed area * length. A helical bar's every z-slice is the same section rotated, so by
  /// Cavalieri's principle its volume is exactly exposed area * length, as for a straight bar.
  double mass_per_lifter_kg = 0;
  double mass_per_length_kg_m = 0;  ///< all lifters, per metre of mill length
  double total_lifter_mass_kg = 0;  ///< all lifters over the mill length
  /// Angle from the radial direction of the chord from the face's base corner to the top of that face (where it
  /// reaches the lifter's full height on that side, or the ridge), > 0 leaning towards the centre line
  /// (FaceAngles, geometry/profiles/profile.hpp).
  double leading_face_angle_rad = 0;
  double trailing_face_angle_rad = 0;
  double footprint_angle_rad = 0;   ///< angle at the mill axis spanned by one lifter where it meets the shell
  double gap_at_shell_m = 0;        ///< arc length of bare shell between neighbouring lifters (< 0: they overlap)
  double gap_chord_at_shell_m = 0;  ///< the same gap as a straight chord (what a ball must pass through)
  /// The rows on either side of the narrowest gap (indices into MillGeometry::lifter_rows; -1 without lifters).
  int gap_row_before = -1, gap_row_after = -1;
  std::vector<LifterRowProperties> rows;  ///< one per row with lifters, in MillGeometry::lifter_rows order
};

/// Areas, masses and face angles of a mill's lifters (zeros for a plain shell except the open area/volume).
MillProperties mill_properties(const MillGeometry& mill);

}  // namespace liftopt::geometry
