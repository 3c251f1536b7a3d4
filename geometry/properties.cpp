#include "geometry/properties.hpp"

#include <cmath>

#include "core/units.hpp"
#include "geometry/exposed.hpp"

namespace liftopt::geometry {

MillProperties mill_properties(const MillGeometry& mill) {
  MillProperties r;
  const double R = mill.radius_m(), L = mill.length_m;
  const int n = mill.lifters.count > 0 ? mill.lifters.count : 0;
  r.open_area_m2 = core::pi * R * R;
  r.open_volume_m3 = r.open_area_m2 * L;
  if (n == 0) return r;
  const LifterProfile& prof = mill.lifters.profile;
  const Outline o = profile_outline(prof);
  r.lifter_height_m = profile_height_m(prof);
  r.lifter_width_m = profile_width_m(prof);
  r.profile_area_m2 = profile_area_m2(prof);
  r.exposed_area_m2 = outline_disc_intersection_area_m2(o, core::Vec2(0, R), R);
  r.lifter_area_ratio = n * r.exposed_area_m2 / (core::pi * R * R);
  r.open_area_m2 -= n * r.exposed_area_m2;
  r.open_volume_m3 = r.open_area_m2 * L;
  const double rho = mill.lifters.density_kg_m3;
  r.mass_per_lifter_kg = rho * r.exposed_area_m2 * L;
  r.mass_per_length_kg_m = rho * n * r.exposed_area_m2;
  r.total_lifter_mass_kg = r.mass_per_lifter_kg * n;
  const FaceAngles fa = profile_face_angles(prof);
  r.leading_face_angle_rad = fa.leading;
  r.trailing_face_angle_rad = fa.trailing;
  const ExposedBoundary ex = exposed_boundary(o, R);
  for (const ExposedPiece& pc : ex.pieces) r.exposed_perimeter_m += pc.is_arc ? pc.radius * (pc.a1 - pc.a0) : pc.t1 - pc.t0;
  if (!ex.pieces.empty()) {
    // The chain starts where the leading face enters the shell (u > 0) and ends where the trailing side leaves it.
    const core::Vec2 a = ex.pieces.front().start, b = ex.pieces.back().end;
    r.footprint_angle_rad = std::atan2(a.x(), R - a.y()) - std::atan2(b.x(), R - b.y());
  }
  const double gap_angle = 2 * core::pi / n - r.footprint_angle_rad;
  r.gap_at_shell_m = R * gap_angle;
  r.gap_chord_at_shell_m = 2 * R * std::sin(0.5 * gap_angle);
  return r;
}

}  // namespace liftopt::geometry
