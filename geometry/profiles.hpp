#pragma once
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "geometry/outline.hpp"

/// Lifter cross-section profiles (DESIGN.md section 2). Each is a small named struct with `name`, `problems()`
/// (empty when the dimensions make sense) and `outline()`. Add a profile: one struct here, one line in
/// LifterProfile. All lengths in m, angles in rad.
namespace liftopt::geometry {

/// Rectangular bar, seeds 000 and 001.
struct Rectangular {
  static constexpr std::string_view name = "rectangular";
  double height_m = 0, width_m = 0;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// Trapezoidal bar (seeds 001, 003): flat top of top_width_m, both faces leaning inward symmetrically.
struct Trapezoidal {
  static constexpr std::string_view name = "trapezoidal";
  double height_m = 0, width_m = 0, top_width_m = 0;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// Isosceles triangle (seed 001): apex at height_m above the middle of the base.
struct Triangular {
  static constexpr std::string_view name = "triangular";
  double height_m = 0, width_m = 0;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// Ladder / stepped (Hi-Lo) bar (seeds 001, 004): step_count equal steps rising towards the leading (+u) face;
/// the leading face is the full height, the trailing side descends in steps.
struct Ladder {
  static constexpr std::string_view name = "ladder";
  double height_m = 0, width_m = 0;
  int step_count = 2;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// Semicircular (hemispherical) bar (seed 001): a half disc of radius_m, so height = radius, width = 2 radius.
struct Semicircle {
  static constexpr std::string_view name = "semicircle";
  double radius_m = 0;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// Seed 000's "quadratic cubic base with two tilted parts": a rectangular base of base_height_m, topped by a
/// symmetric roof (two tilted faces) rising tilted_height_m to a ridge over the middle.
struct TiltedRoof {
  static constexpr std::string_view name = "tilted_roof";
  double base_height_m = 0, tilted_height_m = 0, width_m = 0;
  std::vector<std::string> problems() const;
  Outline outline() const;
};

/// The closed family of profiles. Add new profiles here.
using LifterProfile = std::variant<Rectangular, Trapezoidal, Triangular, Ladder, Semicircle, TiltedRoof>;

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
/// Area enclosed by a CCW outline (Green's theorem, arcs exact), m^2; equals profile_area_m2 for profile outlines.
double outline_area_m2(const Outline& o);

/// Lifters evenly spaced round the shell.
struct LifterLayout {
  int count = 0;                 ///< 0 = plain shell
  LifterProfile profile = Rectangular{};
  /// Axial length over which a lifter turns once round the mill; +inf = straight bars. Positive = the lifter's
  /// angle grows with z (right-handed helix about +z).
  double helical_pitch_m = std::numeric_limits<double>::infinity();
  double first_lifter_angle_rad = 0;  ///< mill-frame angle of lifter 0's centre line at z = 0
  double density_kg_m3 = 0;           ///< lifter material, for masses (0 = unknown)
  bool is_helical() const { return std::isfinite(helical_pitch_m); }
};

/// The inside of a mill in its own rotating frame (core/frame.hpp): shell, lifters and end lids.
struct MillGeometry {
  double diameter_m = 0;  ///< shell inner diameter
  double length_m = 0;    ///< effective (charge) length between the lids, or the period of a slice
  bool periodic_axial = false;  ///< true: a thin periodic slice with no lids
  LifterLayout lifters;
  double radius_m() const { return diameter_m / 2; }
};

}  // namespace liftopt::geometry
