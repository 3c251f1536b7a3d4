#pragma once
#include <cstddef>
#include <span>

#include "geometry/profiles.hpp"

/// The profile registry: one row per lifter profile, so code that handles every profile (configs, identities,
/// pictures, properties) loops over or looks up rows instead of switching on the profile type.
namespace liftopt::geometry {

/// A profile's name, description and functions, each taking the LifterProfile that holds that profile.
struct ProfileInfo {
  std::string_view name;         ///< the config value, `lifters.profile = "..."`
  std::string_view description;  ///< one line: the shape, its fields, the seeds it comes from
  std::size_t index = 0;         ///< its alternative's position in LifterProfile
  LifterProfile (*example)() = nullptr;  ///< a valid lab-mill-sized instance
  std::vector<std::string> (*problems)(const LifterProfile&) = nullptr;
  Outline (*outline)(const LifterProfile&) = nullptr;
  double (*height_m)(const LifterProfile&) = nullptr;
  double (*width_m)(const LifterProfile&) = nullptr;
  double (*area_m2)(const LifterProfile&) = nullptr;
  FaceAngles (*face_angles)(const LifterProfile&) = nullptr;
  std::vector<ProfileDimension> (*dimensions)(const LifterProfile&) = nullptr;
};

/// Every profile, in LifterProfile order.
std::span<const ProfileInfo> profile_registry();
/// The registry row of the profile held.
const ProfileInfo& profile_info(const LifterProfile& p);

}  // namespace liftopt::geometry
