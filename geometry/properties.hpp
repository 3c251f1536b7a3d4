#pragma once
#include "geometry/profiles.hpp"

namespace liftopt::geometry {

/// Areas, masses and shape figures of a lifter layout (what `liftopt geometry` prints). All SI.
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
};

/// Areas, masses and face angles of a mill's lifters (zeros for a plain shell except the open area/volume).
MillProperties mill_properties(const MillGeometry& mill);

}  // namespace liftopt::geometry
