#include "geometry/profile_registry.hpp"

#include <cassert>
#include <iterator>
#include <type_traits>

namespace liftopt::geometry {
namespace {

template <class P, class V>
struct alternative;
template <class P, class... Ts>
struct alternative<P, std::variant<Ts...>> {
  static constexpr std::size_t count = (std::size_t{std::is_same_v<P, Ts>} + ...);
  static constexpr std::size_t index = [] {
    std::size_t i = 0;
    (void)((std::is_same_v<P, Ts> ? false : (++i, true)) && ...);
    return i;
  }();
};

template <ProfileShape P>
constexpr ProfileInfo row() {
  using A = alternative<P, LifterProfile>;
  static_assert(A::count == 1, "a registered profile must be exactly one alternative of LifterProfile");
  ProfileInfo r;
  r.name = P::name;
  r.description = P::description;
  r.index = A::index;
  r.example = [] { return LifterProfile{P::example()}; };
  r.problems = [](const LifterProfile& p) { return std::get<P>(p).problems(); };
  r.outline = [](const LifterProfile& p) { return std::get<P>(p).outline(); };
  r.height_m = [](const LifterProfile& p) { return std::get<P>(p).total_height_m(); };
  r.width_m = [](const LifterProfile& p) { return std::get<P>(p).base_width_m(); };
  r.area_m2 = [](const LifterProfile& p) { return std::get<P>(p).area_m2(); };
  r.face_angles = [](const LifterProfile& p) { return std::get<P>(p).face_angles(); };
  r.dimensions = [](const LifterProfile& p) { return std::get<P>(p).dimensions(); };
  return r;
}

// The registry: one line per profile, in LifterProfile order.
constexpr ProfileInfo registry[] = {
    row<Rectangular>(),
    row<Trapezoidal>(),
    row<Triangular>(),
    row<Ladder>(),
    row<Semicircle>(),
    row<TiltedRoof>(),
    row<Polyline>(),
};

// profile_info() indexes the table by LifterProfile::index(), so a missing, repeated or misplaced row would hand a
// profile another profile's functions.
constexpr bool rows_match_alternatives() {
  if (std::size(registry) != std::variant_size_v<LifterProfile>) return false;
  for (std::size_t i = 0; i < std::size(registry); ++i)
    if (registry[i].index != i) return false;
  return true;
}
static_assert(rows_match_alternatives(), "the registry must list every LifterProfile alternative once, in order");

}  // namespace

std::span<const ProfileInfo> profile_registry() { return registry; }

const ProfileInfo& profile_info(const LifterProfile& p) {
  assert(p.index() < std::size(registry));
  return registry[p.index()];
}

std::vector<std::string_view> profile_names() {
  std::vector<std::string_view> names;
  for (const ProfileInfo& r : registry) names.push_back(r.name);
  return names;
}

std::string_view profile_name(const LifterProfile& p) { return profile_info(p).name; }
double profile_height_m(const LifterProfile& p) { return profile_info(p).height_m(p); }
double profile_width_m(const LifterProfile& p) { return profile_info(p).width_m(p); }
Outline profile_outline(const LifterProfile& p) { return profile_info(p).outline(p); }
std::vector<std::string> profile_problems(const LifterProfile& p) { return profile_info(p).problems(p); }
double profile_area_m2(const LifterProfile& p) { return profile_info(p).area_m2(p); }
FaceAngles profile_face_angles(const LifterProfile& p) { return profile_info(p).face_angles(p); }
std::vector<ProfileDimension> profile_dimensions(const LifterProfile& p) { return profile_info(p).dimensions(p); }

}  // namespace liftopt::geometry
