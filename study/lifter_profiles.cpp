#include "study/lifter_profiles.hpp"

#include <stdexcept>

namespace liftopt::study {

// One line per profile: its reader, in study/profiles/<name>.cpp.
ProfileReader rectangular_reader();
ProfileReader trapezoidal_reader();
ProfileReader triangular_reader();
ProfileReader ladder_reader();
ProfileReader semicircle_reader();
ProfileReader tilted_roof_reader();
ProfileReader polyline_reader();

const std::vector<ProfileReader>& profile_readers() {
  static const std::vector<ProfileReader> readers = [] {
    std::vector<ProfileReader> r = {rectangular_reader(), trapezoidal_reader(), triangular_reader(),
                                    ladder_reader(),      semicircle_reader(),  tilted_roof_reader(),
                                    polyline_reader()};
    // Every geometry profile has a reader, in the same order (a profile without one could not be configured).
    const auto names = geometry::profile_names();
    if (names.size() != r.size()) throw std::logic_error("study/lifter_profiles.cpp: a geometry profile has no reader");
    for (std::size_t i = 0; i < r.size(); ++i)
      if (names[i] != r[i].name) throw std::logic_error("study/lifter_profiles.cpp: readers out of the geometry's order");
    return r;
  }();
  return readers;
}

const ProfileReader* find_profile_reader(std::string_view name) {
  for (const ProfileReader& r : profile_readers())
    if (r.name == name) return &r;
  return nullptr;
}

std::optional<double> LifterTable::width(std::optional<double> h) {
  if (!active() && !contains("width_m") && !contains("height_width_ratio")) return std::nullopt;
  if (!exactly_one("width_m", "height_width_ratio")) return std::nullopt;
  if (contains("width_m")) return number("width_m", true);
  const auto ratio = number("height_width_ratio", true);
  if (ratio && h) return *h / *ratio;
  return std::nullopt;
}

KeyInfo profile_number_key(std::string_view path, std::string_view unit, double min, double max, bool min_open,
                           bool max_open, std::string_view description, std::string_view profile) {
  KeyInfo k;
  k.path = path, k.type = KeyType::number, k.unit = unit, k.min = min, k.max = max, k.min_open = min_open,
  k.max_open = max_open, k.description = description, k.profiles = {profile};
  return k;
}

KeyInfo profile_text_key(std::string_view path, std::string_view description, std::string_view profile) {
  KeyInfo k;
  k.path = path, k.type = KeyType::text, k.description = description, k.profiles = {profile};
  return k;
}

KeyInfo profile_points_key(std::string_view path, std::string_view unit, std::string_view description,
                           std::string_view profile) {
  KeyInfo k;
  k.path = path, k.type = KeyType::points, k.unit = unit, k.description = description, k.profiles = {profile};
  return k;
}

KeyInfo profile_integer_key(std::string_view path, double min, double max, std::string_view description,
                            std::string_view profile) {
  KeyInfo k;
  k.path = path, k.type = KeyType::integer, k.min = min, k.max = max, k.description = description, k.profiles = {profile};
  return k;
}

}  // namespace liftopt::study
