#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/profiles.hpp"
#include "study/keys.hpp"

/// The config side of the lifter profiles: each profile's reader (study/profiles/<name>.cpp) reads its own keys
/// of the [lifters] table into the geometry's profile, and declares the keys only it has. A new profile is its
/// geometry file, its reader file and one line in each registry (geometry/profile_registry.cpp,
/// study/lifter_profiles.cpp); the key table, the unknown-key and "not used by profile" checks and the search's
/// conditional keys follow from the readers.
namespace liftopt::study {

/// A [lifters] table as a profile reader sees it: typed reads of its keys with the key table's ranges, problems
/// reported at the key's position in the file (or at what set it).
class LifterTable {
 public:
  virtual ~LifterTable() = default;
  /// lifters.count > 0: the profile's dimensions are required.
  virtual bool active() const = 0;
  virtual bool contains(std::string_view field) const = 0;
  virtual std::optional<double> number(std::string_view field, bool required) = 0;
  virtual std::optional<long long> integer(std::string_view field, bool required) = 0;
  /// Exactly one of two alternative keys is given (a problem otherwise).
  virtual bool exactly_one(std::string_view a, std::string_view b) = 0;
  virtual void problem(std::string_view field, const std::string& what) = 0;

  /// lifters.height_m, required when active.
  std::optional<double> height() { return number("height_m", active()); }
  /// The base width: lifters.width_m, or height / lifters.height_width_ratio.
  std::optional<double> width(std::optional<double> height);
};

struct ProfileReader {
  std::string_view name;                  ///< as the geometry names the profile
  /// Every lifters key the profile reads besides the common ones (count, profile, material, placement).
  std::vector<std::string_view> fields;
  std::vector<KeyInfo> own_keys;          ///< the keys only this profile has (type, unit, range)
  geometry::LifterProfile (*read)(LifterTable& table);
};

/// Every profile's reader, one row per profile, in the geometry's order.
const std::vector<ProfileReader>& profile_readers();
/// The reader of a profile, or nullptr.
const ProfileReader* find_profile_reader(std::string_view name);

/// A number key of a profile (for ProfileReader::own_keys).
KeyInfo profile_number_key(std::string_view path, std::string_view unit, double min, double max, bool min_open,
                           bool max_open, std::string_view description, std::string_view profile);
/// An integer key of a profile.
KeyInfo profile_integer_key(std::string_view path, double min, double max, std::string_view description,
                            std::string_view profile);

}  // namespace liftopt::study
