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
  /// A legal but noteworthy value (a clockwise outline read in reverse).
  virtual void warning(std::string_view field, const std::string& what) = 0;
  /// A text key; nullopt (with a problem when required or not text) otherwise.
  virtual std::optional<std::string> text(std::string_view field, bool required) = 0;
  /// A point list `[[x, y], ...]` whose rows have min_columns to max_columns numbers; nullopt, with a problem at
  /// each bad row, when it is not one.
  virtual std::optional<std::vector<std::vector<double>>> rows(std::string_view field, std::size_t min_columns,
                                                               std::size_t max_columns) = 0;
  /// The folder a relative file name in the config is read from: the config file's ("" = the current folder).
  virtual std::string folder() const = 0;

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
/// A text key of a profile (any text).
KeyInfo profile_text_key(std::string_view path, std::string_view description, std::string_view profile);
/// A point-list key of a profile (`[[x, y], ...]` or `[[x, y, bulge], ...]`, in `unit`).
KeyInfo profile_points_key(std::string_view path, std::string_view unit, std::string_view description,
                           std::string_view profile);
/// An integer key of a profile.
KeyInfo profile_integer_key(std::string_view path, double min, double max, std::string_view description,
                            std::string_view profile);

}  // namespace liftopt::study
