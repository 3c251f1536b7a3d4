#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

/// The key table: every setting a study has, as the config names it ("lifters.height_m"), with its type, unit,
/// allowed range and the lifter profiles that use it. It is the one source for what the config reader accepts
/// and says in its messages, for --set, for the keys a search, a sweep or a calibration may vary, and for the
/// README's config reference.
namespace liftopt::study {

/// points: a list of rows of numbers, `[[x, y], ...]` or `[[x, y, bulge], ...]` (a drawn lifter section).
enum class KeyType { number, integer, text, boolean, points };

struct KeyInfo {
  /// The key path; a material's keys as "materials.*.FIELD", a media class's as "media.*.FIELD", a material
  /// pair's as "interactions.*.FIELD" (concretely "interactions.steel/liner.friction"). The lifters keys
  /// "lifters.FIELD" are the single [lifters] table's and, written lifters.NAME.FIELD, every [[lifters]] row's;
  /// only a row's name is "lifters.*.name".
  std::string_view path;
  KeyType type = KeyType::number;
  std::string_view unit;                 ///< SI unit, "" for a ratio or a count
  /// Allowed range of a number or integer (min_open/max_open: the end itself is excluded).
  double min = 0, max = 0;
  bool min_open = false, max_open = false;
  std::vector<std::string_view> choices;   ///< a text key with a closed set of values (empty: any text)
  /// The lifter profiles that use a lifters key (empty: every profile; the key is not profile-specific).
  std::vector<std::string_view> profiles;
  std::string_view description;

  /// The section: "mill", "lifters", "lifters.*" (a row's name), "materials.*", "media.*", "contact" or "run".
  std::string_view section() const { return path.substr(0, path.rfind('.')); }
  std::string_view field() const { return path.substr(path.rfind('.') + 1); }
  /// "[0.02, 20] m", "(0, 0.6]", "0 to 360", "linear, hertz_mindlin", "true or false",
  /// "[[x, y], ...] or [[x, y, bulge], ...] in mm".
  std::string allowed() const;
  /// Whether a number (or integer) is within the range.
  bool in_range(double x) const;
};

/// Every key, section by section, in the order the README lists them.
const std::vector<KeyInfo>& key_table();

/// The entry of a concrete key ("materials.steel.friction", "media.small.count", "media[0].count",
/// "media.0.count", "interactions.steel/liner.friction", "lifters.height_m", a row's "lifters.high.height_m"),
/// or nullptr when there is none.
const KeyInfo* find_key(std::string_view key);

/// The field names of a section ("mill", "lifters", "materials.*", "media.*", "contact", "run"), in table order.
std::vector<std::string> section_fields(std::string_view section);

/// The lifter profiles that use a config key (e.g. "lifters.top_width_m" -> {"trapezoidal"}); empty when the key
/// is not profile-specific. The search makes such keys conditional on the profile.
std::vector<std::string> profiles_using_key(const std::string& key);

}  // namespace liftopt::study
