#pragma once
#include <concepts>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/outline.hpp"

/// What every lifter profile provides (DESIGN.md section 2). A profile is one struct in its own file under
/// geometry/profiles/ that satisfies ProfileShape, plus one line in LifterProfile (geometry/profiles.hpp) and one in
/// the registry table (geometry/profile_registry.cpp). All lengths in m, angles in rad.
namespace liftopt::geometry {

/// Angle from the radial direction of the chord from a face's base corner to the top of that face (where it
/// reaches the lifter's full height on that side, or the ridge), > 0 leaning towards the centre line.
struct FaceAngles {
  double leading = 0, trailing = 0;
};

/// One dimension of a profile as it appears in a design's identity: the field name, its value, and whether it is
/// a count (written as an integer) rather than a length.
struct ProfileDimension {
  std::string key;  ///< a field name, or for a drawn section a vertex coordinate's (vertex_003_x_m)
  double value = 0;
  bool is_count = false;
};

/// The members a profile struct must have. `name` is the config value (`lifters.profile = "..."`), stable: it
/// reaches archives and identities. `example()` is a valid lab-mill-sized instance (the registry's tests run on
/// it, so a new profile is checked without touching them).
template <class P>
concept ProfileShape = requires(const P& p) {
  { P::name } -> std::convertible_to<std::string_view>;
  { P::description } -> std::convertible_to<std::string_view>;
  { P::example() } -> std::same_as<P>;
  { p.problems() } -> std::same_as<std::vector<std::string>>;  // empty when the dimensions make sense
  { p.outline() } -> std::same_as<Outline>;                    // exact, CCW, base on v = 0 from -w/2 to +w/2
  { p.total_height_m() } -> std::same_as<double>;              // top above the base line
  { p.base_width_m() } -> std::same_as<double>;                // along u
  { p.area_m2() } -> std::same_as<double>;                     // closed form, whole section
  { p.face_angles() } -> std::same_as<FaceAngles>;
  { p.dimensions() } -> std::same_as<std::vector<ProfileDimension>>;
};

}  // namespace liftopt::geometry
