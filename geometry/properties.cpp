#include "geometry/properties.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.hpp"
#include "geometry/exposed.hpp"

namespace liftopt::geometry {

namespace {

// One row's per-lifter figures and its lead/trail angles at the shell (from the centre line, rad).
LifterRowProperties row_properties(const LifterLayout& row, double R, double L, double& lead, double& trail) {
  LifterRowProperties r;
  r.name = row.shown_name();
  r.count = row.count;
  const LifterProfile& prof = row.profile;
  const Outline o = profile_outline(prof);
  r.lifter_height_m = profile_height_m(prof);
  r.lifter_width_m = profile_width_m(prof);
  r.profile_area_m2 = profile_area_m2(prof);
  r.exposed_area_m2 = outline_disc_intersection_area_m2(o, core::Vec2(0, R), R);
  r.mass_per_lifter_kg = row.density_kg_m3 * r.exposed_area_m2 * L;
  r.row_mass_kg = r.mass_per_lifter_kg * row.count;
  const FaceAngles fa = profile_face_angles(prof);
  r.leading_face_angle_rad = fa.leading;
  r.trailing_face_angle_rad = fa.trailing;
  const ExposedBoundary ex = exposed_boundary(o, R);
  for (const ExposedPiece& pc : ex.pieces) r.exposed_perimeter_m += pc.is_arc ? pc.radius * (pc.a1 - pc.a0) : pc.t1 - pc.t0;
  lead = trail = 0;
  if (!ex.pieces.empty()) {
    // The chain starts where the leading face enters the shell (u > 0) and ends where the trailing side leaves it.
    const core::Vec2 a = ex.pieces.front().start, b = ex.pieces.back().end;
    lead = std::atan2(a.x(), R - a.y());
    trail = std::atan2(b.x(), R - b.y());
    r.footprint_angle_rad = lead - trail;
  }
  return r;
}

}  // namespace

MillProperties mill_properties(const MillGeometry& mill) {
  MillProperties r;
  const double R = mill.radius_m(), L = mill.length_m;
  r.open_area_m2 = core::pi * R * R;
  r.open_volume_m3 = r.open_area_m2 * L;
  struct Placed {
    double key, lead, trail;  // centre angle from row 0's first lifter in [0, 2 pi); lead/trail angles from it
    int row, index;
  };
  std::vector<Placed> placed;
  std::vector<int> row_of;  // r.rows[i] is mill.lifter_rows[row_of[i]]
  double exposed_all = 0, mass_per_length = 0, total_mass = 0;
  double ref = 0;
  for (std::size_t i = 0; i < mill.lifter_rows.size(); ++i) {
    const LifterLayout& row = mill.lifter_rows[i];
    if (row.count <= 0) continue;
    double lead = 0, trail = 0;
    r.rows.push_back(row_properties(row, R, L, lead, trail));
    const LifterRowProperties& rp = r.rows.back();
    if (row_of.empty()) ref = row.first_lifter_angle_rad;
    row_of.push_back(static_cast<int>(i));
    exposed_all += row.count * rp.exposed_area_m2;
    mass_per_length += row.density_kg_m3 * row.count * rp.exposed_area_m2;
    total_mass += rp.row_mass_kg;
    for (int j = 0; j < row.count; ++j) {
      double key = std::fmod(row.first_lifter_angle_rad + j * (2 * core::pi / row.count) - ref, 2 * core::pi);
      if (key < 0) key += 2 * core::pi;
      placed.push_back({key, lead, trail, static_cast<int>(i), j});
    }
  }
  if (r.rows.empty()) return r;
  const LifterRowProperties& first = r.rows.front();
  r.lifter_height_m = first.lifter_height_m;
  r.lifter_width_m = first.lifter_width_m;
  r.profile_area_m2 = first.profile_area_m2;
  r.exposed_area_m2 = first.exposed_area_m2;
  r.exposed_perimeter_m = first.exposed_perimeter_m;
  r.mass_per_lifter_kg = first.mass_per_lifter_kg;
  r.leading_face_angle_rad = first.leading_face_angle_rad;
  r.trailing_face_angle_rad = first.trailing_face_angle_rad;
  r.footprint_angle_rad = first.footprint_angle_rad;
  r.lifter_area_ratio = exposed_all / (core::pi * R * R);
  r.open_area_m2 -= exposed_all;
  r.open_volume_m3 = r.open_area_m2 * L;
  r.mass_per_length_kg_m = mass_per_length;
  r.total_lifter_mass_kg = total_mass;
  double gap_angle = 0;
  if (r.rows.size() == 1) {
    // One row: every gap is the same.
    gap_angle = 2 * core::pi / first.count - first.footprint_angle_rad;
    r.gap_row_before = r.gap_row_after = row_of.front();
  } else {
    // Several rows: the narrowest bare shell between angular neighbours, whichever rows they belong to.
    std::stable_sort(placed.begin(), placed.end(), [](const Placed& a, const Placed& b) { return a.key < b.key; });
    gap_angle = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < placed.size(); ++i) {
      const Placed& a = placed[i];
      const Placed& b = placed[(i + 1) % placed.size()];
      const double next = i + 1 < placed.size() ? b.key : b.key + 2 * core::pi;
      const double g = (next + b.trail) - (a.key + a.lead);
      if (g < gap_angle) gap_angle = g, r.gap_row_before = a.row, r.gap_row_after = b.row;
    }
  }
  r.gap_at_shell_m = R * gap_angle;
  r.gap_chord_at_shell_m = 2 * R * std::sin(0.5 * gap_angle);
  return r;
}

}  // namespace liftopt::geometry
