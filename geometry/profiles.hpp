#pragma once
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "geometry/profiles/ladder.hpp"
#include "geometry/profiles/polyline.hpp"
#include "geometry/profiles/rectangular.hpp"
#include "geometry/profiles/semicircle.hpp"
#include "geometry/profiles/tilted_roof.hpp"
#include "geometry/profiles/trapezoidal.hpp"
#include "geometry/profiles/triangular.hpp"

/// Lifter cross-section profiles (DESIGN.md section 2). Each profile is one struct in its own file under
/// geometry/profiles/ (its fields, outline, checks, name and description; see geometry/profiles/profile.hpp for
/// what it must provide). Add a profile: its file, one alternative in LifterProfile below and one line in the
/// registry table (geometry/profile_registry.cpp). The functions here dispatch through that table.
/// All lengths in m, angles in rad.
namespace liftopt::geometry {

/// The closed family of profiles, in the order configs and error messages list them.
using LifterProfile = std::variant<Rectangular, Trapezoidal, Triangular, Ladder, Semicircle, TiltedRoof, Polyline>;

/// Short names of every profile, in LifterProfile order (for error messages and configs).
std::vector<std::string_view> profile_names();
/// The short name of the profile held (`rectangular`, ..., `tilted_roof`).
std::string_view profile_name(const LifterProfile& p);
/// Total height above the base line (v = 0), m; the semicircle's radius, the tilted roof's base + tilted height.
double profile_height_m(const LifterProfile& p);
/// Base width along u, m; twice the radius for the semicircle.
double profile_width_m(const LifterProfile& p);
/// The exact CCW outline in the lifter's local frame (base on v = 0 from -w/2 to +w/2).
Outline profile_outline(const LifterProfile& p);
/// Every dimension problem of the profile, each naming the field, its value and what is allowed; empty if fine.
std::vector<std::string> profile_problems(const LifterProfile& p);
/// Closed-form area of the whole cross-section (including the part buried in the shell), m^2.
double profile_area_m2(const LifterProfile& p);
/// Leading and trailing face angles (geometry/profiles/profile.hpp), rad.
FaceAngles profile_face_angles(const LifterProfile& p);
/// The profile's fields by name, in the order its struct declares them (a design's identity lists them).
std::vector<ProfileDimension> profile_dimensions(const LifterProfile& p);

/// One row of lifters evenly spaced round the shell (a hi-lo liner has two rows, the second offset).
struct LifterLayout {
  /// The row's name as the config gives it in a [[lifters]] array ("high"); empty for the single [lifters]
  /// table, whose keys are lifters.FIELD rather than lifters.NAME.FIELD.
  std::string name;
  int count = 0;                 ///< 0 = no lifters in this row
  LifterProfile profile = Rectangular{};
  /// Axial length over which a lifter turns once round the mill; +inf = straight bars. Positive = the lifter's
  /// angle grows with z (right-handed helix about +z).
  double helical_pitch_m = std::numeric_limits<double>::infinity();
  double first_lifter_angle_rad = 0;  ///< mill-frame angle of lifter 0's centre line at z = 0
  double density_kg_m3 = 0;           ///< lifter material, for masses (0 = unknown)
  bool is_helical() const { return std::isfinite(helical_pitch_m); }
  /// The prefix of the row's config keys in messages: "lifters." for the single table, "lifters.NAME." for a row.
  std::string key_prefix() const { return name.empty() ? "lifters." : "lifters." + name + "."; }
  /// The row's name for people: "lifters" for the single table.
  std::string shown_name() const { return name.empty() ? "lifters" : name; }
};

/// The inside of a mill in its own rotating frame (core/frame.hpp): shell, lifters and end lids.
struct MillGeometry {
  /// Inside diameter over the liner plates: the surface the balls touch, which every lifter stands on. A flat
  /// plate's thickness lies outside it; a profiled plate (wave, step) is a lifter row of its own.
  double diameter_m = 0;
  double length_m = 0;    ///< effective (charge) length between the lids, or the period of a slice
  bool periodic_axial = false;  ///< true: a thin periodic slice with no lids
  /// The lifter rows; lifters are numbered globally, row 0's first (WallContact::index, LifterLoad). A plain
  /// shell has rows with count 0 (or none).
  std::vector<LifterLayout> lifter_rows{LifterLayout{}};
  double radius_m() const { return diameter_m / 2; }
  /// Lifters in every row.
  int lifter_count() const {
    int n = 0;
    for (const LifterLayout& r : lifter_rows) n += r.count > 0 ? r.count : 0;
    return n;
  }
  /// The global number of row `row`'s first lifter.
  int first_lifter_index(std::size_t row) const {
    int n = 0;
    for (std::size_t i = 0; i < row && i < lifter_rows.size(); ++i) n += lifter_rows[i].count > 0 ? lifter_rows[i].count : 0;
    return n;
  }
};

}  // namespace liftopt::geometry
