#include "study/read_spec.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "objectives/objective_table.hpp"
#include "study/charge.hpp"
#include "study/evaluation.hpp"
#include "study/mill_case.hpp"
#include "study/external_evaluator.hpp"
#include "study/keys.hpp"
#include "study/lifter_profiles.hpp"

namespace liftopt::study {
namespace {

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string fmt_double(double x) { return core::format_general(x, 10); }

/// "got X; allowed ..." for an integer beyond +-2^53 where a number is read.
std::string inexact_integer_message(const Node& n) {
  return "integer out of range for a number (got " + n.literal() + "; allowed: integers within +-2^53 = +-" +
         std::to_string(max_exact_integer) + ", or a decimal such as 1.5e16)";
}

/// Collects problems while reading one file; every message carries its position.
class Reader {
 public:
  Reader(std::string file, std::map<std::string, std::string> set_by)
      : file_(std::move(file)), set_by_(std::move(set_by)) {}

  std::string where(const Node* n, const std::string& key) const {
    if (auto it = set_by_.find(key); it != set_by_.end()) return it->second;
    if (n && n->where().line > 0)
      return file_ + ":" + std::to_string(n->where().line) + ":" + std::to_string(n->where().column);
    return file_;
  }
  void problem(const Node* n, const std::string& key, const std::string& what) {
    problems.push_back(where(n, key) + ": " + key + ": " + what);
  }
  void warning(const Node* n, const std::string& key, const std::string& what) {
    warnings.push_back(where(n, key) + ": warning: " + key + ": " + what);
  }

  /// Unknown keys are errors: a typo can waste hours of DEM time. The message points at the key itself.
  void reject_unknown(const Node& t, const std::string& prefix, const std::vector<std::string>& known) {
    for (auto&& [k, v] : *t.as_table()) {
      const std::string& key = k;
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const std::string full = prefix + key, what = "unknown key (known: " + join(known) + ")";
      if (set_by_.count(full) || v.key_where().line == 0) problem(&v, full, what);
      else
        problems.push_back(file_ + ":" + std::to_string(v.key_where().line) + ":" +
                           std::to_string(v.key_where().column) + ": " + full + ": " + what);
    }
  }

  const Node* table(const Node& parent, const std::string& name, const std::string& prefix,
                           bool required) {
    const Node* n = parent.get(name);
    if (!n) {
      if (required) problems.push_back(file_ + ": [" + prefix + name + "]: missing required table");
      return nullptr;
    }
    if (!n->is_table()) {
      problem(n, prefix + name, "must be a table (got " + n->type_name() + ")");
      return nullptr;
    }
    return n;
  }

  /// A number in [lo, hi] (open ends when lo_open/hi_open). Integers are accepted where numbers are.
  std::optional<double> number(const Node& t, const std::string& prefix, const std::string& key,
                               bool required, double lo, double hi, bool lo_open = false, bool hi_open = false,
                               const std::string& unit = "") {
    const Node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key" + (unit.empty() ? "" : " [" + unit + "]"));
      return std::nullopt;
    }
    if (!n->is_number()) {
      problem(n, full, "must be a number (got " + n->type_name() + " " + n->shown() + ")");
      return std::nullopt;
    }
    const std::optional<double> exact = n->as_double();
    if (!exact) {
      problem(n, full, inexact_integer_message(*n));
      return std::nullopt;
    }
    const double x = *exact;
    const bool below = lo_open ? !(x > lo) : !(x >= lo);
    const bool above = hi_open ? !(x < hi) : !(x <= hi);
    if (!std::isfinite(x) || below || above) {
      std::string allowed = (lo_open ? "(" : "[") + fmt_double(lo) + ", " +
                            (std::isinf(hi) ? std::string("inf") : fmt_double(hi)) + (hi_open ? ")" : "]");
      problem(n, full, "out of range (got " + n->shown() + "; allowed " + allowed + (unit.empty() ? "" : " " + unit) + ")");
      return std::nullopt;
    }
    return x;
  }

  std::optional<long long> integer(const Node& t, const std::string& prefix, const std::string& key,
                                   bool required, long long lo, long long hi) {
    const Node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key");
      return std::nullopt;
    }
    if (!n->is_integer()) {
      problem(n, full, "must be an integer (got " + n->type_name() + " " + n->shown() + ")");
      return std::nullopt;
    }
    const long long x = *n->as_integer();
    if (x < lo || x > hi) {
      problem(n, full, "out of range (got " + n->shown() + "; allowed " + std::to_string(lo) + " to " + std::to_string(hi) + ")");
      return std::nullopt;
    }
    return x;
  }

  std::optional<std::string> string(const Node& t, const std::string& prefix, const std::string& key,
                                    bool required, const std::vector<std::string>& choices) {
    const Node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key");
      return std::nullopt;
    }
    if (!n->is_string()) {
      problem(n, full, "must be a string (got " + n->type_name() + " " + n->shown() + ")");
      return std::nullopt;
    }
    std::string s = *n->as_string();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
      problem(n, full, "unknown value (got \"" + s + "\"; allowed: " + join(choices) + ")");
      return std::nullopt;
    }
    return s;
  }

  /// A setting of the key table (study/keys.hpp): its range, unit and choices come from there.
  std::optional<double> number(const Node& t, const std::string& prefix, const std::string& key, bool required) {
    const KeyInfo& k = info(prefix + key);
    return number(t, prefix, key, required, k.min, k.max, k.min_open, k.max_open, std::string(k.unit));
  }
  std::optional<long long> integer(const Node& t, const std::string& prefix, const std::string& key, bool required) {
    const KeyInfo& k = info(prefix + key);
    return integer(t, prefix, key, required, static_cast<long long>(k.min),
                   k.max >= 9.2233720368547e18 ? std::numeric_limits<long long>::max() : static_cast<long long>(k.max));
  }
  std::optional<std::string> string(const Node& t, const std::string& prefix, const std::string& key, bool required) {
    const KeyInfo& k = info(prefix + key);
    return string(t, prefix, key, required, std::vector<std::string>(k.choices.begin(), k.choices.end()));
  }

  std::optional<bool> boolean(const Node& t, const std::string& prefix, const std::string& key) {
    const Node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) {
      problem(n, prefix + key, "must be true or false (got " + n->type_name() + " " + n->shown() + ")");
      return std::nullopt;
    }
    return *n->as_boolean();
  }

  /// Exactly one of two alternative keys.
  bool exactly_one(const Node& t, const std::string& prefix, const std::string& a, const std::string& b) {
    const bool has_a = t.contains(a), has_b = t.contains(b);
    if (has_a && has_b) {
      problem(t.get(b), prefix + b, "give either " + prefix + a + " or " + prefix + b + ", not both");
      return false;
    }
    if (!has_a && !has_b) {
      problems.push_back(file_ + ": " + prefix + a + ": missing required key (or give " + prefix + b + ")");
      return false;
    }
    return true;
  }

  const std::string& file() const { return file_; }
  /// Whether `key` was set on top of the file (--set, a design, a sweep point).
  bool is_set(const std::string& key) const { return set_by_.count(key) > 0; }

  /// The key table's entry of a key the reader reads (every such key is in the table: a missing one is a bug).
  static const KeyInfo& info(const std::string& key) {
    const KeyInfo* k = find_key(key);
    if (!k) throw std::logic_error("config key " + key + " is not in the key table (study/keys.cpp)");
    return *k;
  }
  std::vector<std::string> problems, warnings;

 private:
  std::string file_;
  std::map<std::string, std::string> set_by_;
};

// ---------------------------------------------------------------------------------------------------------

void read_mill(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "mill", "", true);
  if (!t) return;
  const std::string p = "mill.";
  r.reject_unknown(*t, p, section_fields("mill"));
  c.mill.diameter_m = r.number(*t, p, "diameter_m", true).value_or(0);
  c.mill.length_m = r.number(*t, p, "length_m", true).value_or(0);
  if (r.exactly_one(*t, p, "speed_rpm", "speed_fraction_critical")) {
    if (t->contains("speed_rpm"))
      // 0 would be a mill at rest: no revolution ends, so the measured window would have no length
      c.mill.speed_rpm = r.number(*t, p, "speed_rpm", true).value_or(0);
    else
      c.mill.speed_fraction_critical = r.number(*t, p, "speed_fraction_critical", true).value_or(0);
  }
  c.mill.periodic_axial = r.string(*t, p, "axial_boundary", false).value_or("lids") == "periodic";
  c.mill.shell_material = r.string(*t, p, "shell_material", true).value_or("");
  c.mill.lid_material = r.string(*t, p, "lid_material", false).value_or(c.mill.shell_material);
  c.mill.belly_length_m = r.number(*t, p, "belly_length_m", false).value_or(0);
}

/// One lifter row's table for a profile reader (the single [lifters] table, keys "lifters.", or a [[lifters]]
/// row, keys "lifters.NAME."): the Reader's checks with the key table's ranges.
class LifterTableReader final : public LifterTable {
 public:
  LifterTableReader(Reader& r, const Node& t, bool active, std::string prefix)
      : r_(r), t_(t), active_(active), prefix_(std::move(prefix)) {}
  bool active() const override { return active_; }
  bool contains(std::string_view field) const override { return t_.contains(field); }
  std::optional<double> number(std::string_view field, bool required) override {
    return r_.number(t_, prefix_, std::string(field), required);
  }
  std::optional<long long> integer(std::string_view field, bool required) override {
    return r_.integer(t_, prefix_, std::string(field), required);
  }
  bool exactly_one(std::string_view a, std::string_view b) override {
    return r_.exactly_one(t_, prefix_, std::string(a), std::string(b));
  }
  void problem(std::string_view field, const std::string& what) override {
    r_.problem(t_.get(field), prefix_ + std::string(field), what);
  }
  void warning(std::string_view field, const std::string& what) override {
    r_.warning(t_.get(field), prefix_ + std::string(field), what);
  }
  std::optional<std::string> text(std::string_view field, bool required) override {
    return r_.string(t_, prefix_, std::string(field), required);
  }
  std::optional<std::vector<std::vector<double>>> rows(std::string_view field, std::size_t min_columns,
                                                       std::size_t max_columns) override {
    const std::string key = prefix_ + std::string(field);  // a row's key is named as lifters.NAME.FIELD
    const Node* n = t_.get(field);
    if (!n) return std::nullopt;
    const std::string allowed = Reader::info("lifters." + std::string(field)).allowed();
    const Array* a = n->as_array();
    if (!a || a->empty()) {
      r_.problem(n, key, "must be a non-empty list of points (got " + n->shown() + "; allowed: " + allowed + ")");
      return std::nullopt;
    }
    std::vector<std::vector<double>> out;
    bool ok = true;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const Node& row = (*a)[i];
      const std::string at = key + "[" + std::to_string(i) + "]";
      const Array* cells = row.as_array();
      if (!cells || cells->size() < min_columns || cells->size() > max_columns) {
        r_.problem(&row, at, "must be a point of " + std::to_string(min_columns) + " to " + std::to_string(max_columns) +
                                 " numbers (got " + shown_row(row) + "; allowed: " + allowed + ")");
        ok = false;
        continue;
      }
      std::vector<double> x;
      for (const Node& c : *cells) {
        const std::optional<double> v = c.is_number() ? c.as_double() : std::nullopt;
        if (!v || !std::isfinite(*v)) {
          r_.problem(&c, at, "not a finite number (got " + c.shown() + "; allowed: " + allowed + ")");
          ok = false;
          break;
        }
        x.push_back(*v);
      }
      out.push_back(std::move(x));
    }
    if (!ok) return std::nullopt;
    return out;
  }
  // A row as the user wrote it: [0, 10, 0.1, 4].
  static std::string shown_row(const Node& row) {
    const Array* cells = row.as_array();
    if (!cells) return row.shown();
    std::string s = "[";
    for (std::size_t i = 0; i < cells->size(); ++i) {
      const Node& c = (*cells)[i];
      const std::optional<double> x = c.is_number() ? c.as_double() : std::nullopt;
      s += (i ? ", " : "") + (x ? fmt_double(*x) : c.shown());
    }
    return s + "]";
  }
  std::string folder() const override { return std::filesystem::path(r_.file()).parent_path().string(); }

 private:
  Reader& r_;
  const Node& t_;
  bool active_;
  std::string prefix_;
};

/// A [[lifters]] row's name: a plain identifier (letters, digits, '_', not starting with a digit), so that
/// lifters.NAME.FIELD is one unambiguous key.
bool plain_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; });
}

/// A row's key as messages and --set name it: lifters.FIELD for the single table, lifters.NAME.FIELD for a row.
std::string lifter_key(const LiftersSpec& row, const std::string& field) {
  return (row.name.empty() ? "lifters." : "lifters." + row.name + ".") + field;
}

void read_lifter_row(Reader& r, const Node& table, const std::string& p, LiftersSpec& L, const std::vector<std::string>& known) {
  const Node* t = &table;
  r.reject_unknown(*t, p, known);
  L.count = static_cast<int>(r.integer(*t, p, "count", true).value_or(0));
  if (const Node* n = t->get("helical_pitch_m"); n && n->is_floating_point() && std::isinf(*n->as_double())) {
    L.helical_pitch_m = std::numeric_limits<double>::infinity();  // "inf" = straight, so a search can choose it
  } else if (auto pitch = r.number(*t, p, "helical_pitch_m", false)) {
    if (*pitch == 0) r.problem(t->get("helical_pitch_m"), p + "helical_pitch_m", "must not be 0 (got 0; omit the key for straight lifters)");
    else L.helical_pitch_m = *pitch;
  }
  L.first_lifter_angle_rad = core::deg_to_rad(r.number(*t, p, "first_lifter_angle_deg", false).value_or(0));
  L.max_height_fraction_of_radius = r.number(*t, p, "max_height_fraction_of_radius", false).value_or(0.25);
  const bool active = L.count > 0;
  L.material = r.string(*t, p, "material", active).value_or("");
  const auto profile = r.string(*t, p, "profile", active);
  if (!profile) return;
  L.profile = *profile;
  for (const auto& k : section_fields("lifters")) {
    const std::vector<std::string> users = profiles_using_key("lifters." + k);  // in name order
    if (t->contains(k) && !users.empty() && std::find(users.begin(), users.end(), L.profile) == users.end())
      r.problem(t->get(k), p + k, "not used by profile '" + L.profile + "' (used by: " + join(users) + ")");
  }
  // The profile's own reader (study/profiles/<name>.cpp) reads its dimensions.
  LifterTableReader reader(r, *t, active, p);
  L.shape = find_profile_reader(L.profile)->read(reader);
}

void read_lifters(Reader& r, const Node& doc, MillSpec& c) {
  const Node* n = doc.get("lifters");
  if (!n) return;
  if (n->is_table()) {
    read_lifter_row(r, *n, "lifters.", c.lifter_rows.front(), section_fields("lifters"));
    return;
  }
  const Array* arr = n->as_array();
  if (!arr || arr->empty()) {
    r.problem(n, "lifters", "must be one table [lifters] or an array of tables [[lifters]], each a row with a name (got " +
                                (arr ? std::string("an empty array") : n->type_name()) + ")");
    return;
  }
  // A row knows the single table's keys and its name.
  std::vector<std::string> known = section_fields("lifters.*");
  for (const auto& k : section_fields("lifters")) known.push_back(k);
  c.lifter_rows_given = true;
  c.lifter_rows.clear();
  std::map<std::string, std::size_t> seen;  // name -> row
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const Node& e = (*arr)[i];
    const std::string at = "lifters[" + std::to_string(i) + "]";
    if (!e.is_table()) {
      r.problem(&e, at, "must be a table (got " + e.type_name() + ")");
      continue;
    }
    const Node* name = e.get("name");
    const std::string* s = name ? name->as_string() : nullptr;
    if (!name) {
      r.problem(&e, at + ".name", "missing required key: every [[lifters]] row needs a name (e.g. name = \"high\"); its keys are then lifters.NAME.FIELD");
      continue;
    }
    if (!s || !plain_identifier(*s)) {
      r.problem(name, at + ".name", "must be a plain identifier: letters, digits and '_', not starting with a digit (got " +
                                        name->shown() + ")");
      continue;
    }
    if (auto it = seen.find(*s); it != seen.end()) {
      r.problem(name, at + ".name", "duplicate row name \"" + *s + "\" (also lifters[" + std::to_string(it->second) +
                                        "]; allowed: a name no other [[lifters]] row has)");
      continue;
    }
    seen[*s] = i;
    LiftersSpec row;
    row.name = *s;
    read_lifter_row(r, e, "lifters." + *s + ".", row, known);
    c.lifter_rows.push_back(std::move(row));
  }
  if (c.lifter_rows.empty()) c.lifter_rows.push_back(LiftersSpec{});  // every row was refused above
}

void read_materials(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "materials", "", true);
  if (!t) return;
  for (auto&& [k, v] : *t->as_table()) {
    const std::string& name = k;
    const std::string p = "materials." + name + ".";
    if (!v.is_table()) {
      r.problem(&v, "materials." + name, "must be a table [materials." + name + "] (got " + v.type_name() + ")");
      continue;
    }
    const Node& m = v;
    r.reject_unknown(m, p, section_fields("materials.*"));
    MaterialSpec mc;
    mc.name = name;
    mc.density_kg_m3 = r.number(m, p, "density_kg_m3", true).value_or(0);
    mc.kn_N_m = r.number(m, p, "kn_N_m", false);
    mc.ks_N_m = r.number(m, p, "ks_N_m", false);
    mc.poisson_ratio = r.number(m, p, "poisson_ratio", false);
    if (m.contains("youngs_modulus_Pa") && m.contains("shear_modulus_Pa"))
      r.problem(m.get("shear_modulus_Pa"), p + "shear_modulus_Pa", "give either youngs_modulus_Pa or shear_modulus_Pa, not both");
    mc.youngs_modulus_Pa = r.number(m, p, "youngs_modulus_Pa", false);
    mc.shear_modulus_Pa = r.number(m, p, "shear_modulus_Pa", false);
    if (mc.shear_modulus_Pa && mc.poisson_ratio && !mc.youngs_modulus_Pa)
      mc.youngs_modulus_Pa = 2 * *mc.shear_modulus_Pa * (1 + *mc.poisson_ratio);
    if (mc.youngs_modulus_Pa && mc.poisson_ratio && !mc.shear_modulus_Pa)
      mc.shear_modulus_Pa = *mc.youngs_modulus_Pa / (2 * (1 + *mc.poisson_ratio));
    mc.restitution = r.number(m, p, "restitution", false).value_or(0.5);
    mc.friction = r.number(m, p, "friction", false).value_or(0.5);
    mc.rolling_friction = r.number(m, p, "rolling_friction", false).value_or(0.0);
    c.materials[name] = mc;
  }
}

/// [interactions."A/B"]: one row per material pair, each material defined, the pair given once in either order.
/// Read after the materials and the contact model.
void read_interactions(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "interactions", "", false);
  if (!t) return;
  std::vector<std::string> known;
  for (const auto& [n, _] : c.materials) known.push_back(n);
  std::map<std::string, std::string> seen;  // pair name -> the key it was first given as
  for (auto&& [k, v] : *t->as_table()) {
    const std::string& key = k;
    const std::string at = "interactions.\"" + key + "\"";
    const auto slash = key.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == key.size() || key.find('/', slash + 1) != std::string::npos) {
      r.problem(&v, at, "a row's key is two material names joined by '/', e.g. [interactions.\"steel/liner\"] (got \"" + key + "\")");
      continue;
    }
    if (!v.is_table()) {
      r.problem(&v, at, "must be a table [interactions.\"" + key + "\"] (got " + v.type_name() + ")");
      continue;
    }
    InteractionSpec row;
    row.material_a = key.substr(0, slash), row.material_b = key.substr(slash + 1);
    // a row made by --set (no line in the file) is named by the --set that made it
    auto row_problem = [&](const std::string& what) {
      if (v.where().line == 0)
        for (auto&& [f, fv] : *v.as_table())
          if (r.is_set("interactions." + key + "." + f)) return r.problem(&fv, "interactions." + key + "." + f, what);
      r.problem(&v, at, what);
    };
    bool good = true;
    for (const std::string& name : {row.material_a, row.material_b})
      if (!c.materials.count(name)) {
        row_problem("unknown material \"" + name + "\" (defined: " + join(known) + ")");
        good = false;
      }
    if (auto [it, fresh] = seen.emplace(row.pair_name(), key); !fresh) {
      row_problem("the pair is given twice (also as interactions.\"" + it->second + "\"; give each pair once, in either order)");
      good = false;
    }
    const std::string p = "interactions." + key + ".";
    r.reject_unknown(v, p, section_fields("interactions.*"));
    row.friction = r.number(v, p, "friction", false);
    row.restitution = r.number(v, p, "restitution", false);
    row.rolling_friction = r.number(v, p, "rolling_friction", false);
    row.kn_N_m = r.number(v, p, "kn_N_m", false);
    row.ks_N_m = r.number(v, p, "ks_N_m", false);
    if (c.contact.model != "linear")
      for (const char* f : {"kn_N_m", "ks_N_m"})
        if (v.contains(f))
          r.warning(v.get(f), p + f, "not used by contact.model = \"" + c.contact.model + "\" (it keeps the pair's E* and G* from the two materials)");
    if (good) c.interactions.push_back(row);
  }
}

/// size_distribution_mm = [[d_mm, mass_fraction], ...]: positive, distinct diameters within diameter_m's range,
/// fractions in (0, 1] summing to 1 within 1e-3.
void read_size_distribution(Reader& r, const Node& n, const std::string& key, MediaSpec& mc) {
  const Array* rows = n.as_array();
  if (!rows || rows->empty()) {
    r.problem(&n, key, "must be a non-empty array of [diameter_mm, mass_fraction] pairs, e.g. [[20, 0.5], [15, 0.5]] (got " + n.shown() + ")");
    return;
  }
  const KeyInfo& d = Reader::info("media.*.diameter_m");
  std::vector<std::pair<double, double>> sizes;
  double sum = 0;
  for (std::size_t k = 0; k < rows->size(); ++k) {
    const Node& e = (*rows)[k];
    const std::string at = key + "[" + std::to_string(k) + "]";
    const Array* pair = e.as_array();
    const bool numbers = pair && pair->size() == 2 && (*pair)[0].as_double() && (*pair)[1].as_double();
    if (!numbers) {
      r.problem(&e, at, "must be a pair [diameter_mm, mass_fraction] of numbers (got " + e.literal() + ")");
      return;
    }
    const double d_mm = *(*pair)[0].as_double(), f = *(*pair)[1].as_double();
    if (!d.in_range(d_mm / 1000)) {
      r.problem(&e, at, "diameter out of range (got " + fmt_double(d_mm) + " mm; allowed (0, " + fmt_double(d.max * 1000) + "] mm)");
      return;
    }
    if (!(f > 0 && f <= 1)) {
      r.problem(&e, at, "mass fraction out of range (got " + fmt_double(f) + "; allowed (0, 1])");
      return;
    }
    for (const auto& [other, _] : sizes)
      if (other == d_mm) {
        r.problem(&e, at, "diameter " + fmt_double(d_mm) + " mm is given twice (each size once)");
        return;
      }
    sizes.emplace_back(d_mm, f);
    sum += f;
  }
  if (!(std::abs(sum - 1) <= 1e-3)) {
    r.problem(&n, key, "the mass fractions sum to " + fmt_double(sum) + " (allowed: 1 within 1e-3)");
    return;
  }
  mc.size_distribution_mm = sizes;
  for (const auto& [d_mm, _] : sizes) mc.diameter_m = std::max(mc.diameter_m, d_mm / 1000);
}

void read_media(Reader& r, const Node& doc, MillSpec& c) {
  const Node* n = doc.get("media");
  if (!n) {
    r.problems.push_back(r.file() + ": [[media]]: missing: at least one size class of grinding media is required");
    return;
  }
  const Array* arr = n->as_array();
  if (!arr || arr->empty()) {
    r.problem(n, "media", "must be an array of tables [[media]] (got " + n->type_name() + ")");
    return;
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const Node* e = &(*arr)[i];
    const std::string p = "media[" + std::to_string(i) + "].";
    if (!e->is_table()) {
      r.problem(e, "media[" + std::to_string(i) + "]", "must be a table (got " + e->type_name() + ")");
      continue;
    }
    const Node& m = *e;
    std::vector<std::string> known = section_fields("media.*");
    known.insert(known.begin() + 3, "size_distribution_mm");  // a list, so not a --set or search key of the table
    r.reject_unknown(m, p, known);
    MediaSpec mc;
    mc.name = r.string(m, p, "name", false).value_or("media" + std::to_string(i));
    mc.kind = r.string(m, p, "kind", false).value_or("balls");
    if (m.contains("size_distribution_mm")) {
      if (m.contains("diameter_m"))
        r.problem(m.get("diameter_m"), p + "diameter_m", "give either " + p + "diameter_m or " + p + "size_distribution_mm, not both");
      read_size_distribution(r, *m.get("size_distribution_mm"), p + "size_distribution_mm", mc);
    } else {
      mc.diameter_m = r.number(m, p, "diameter_m", true).value_or(0);
    }
    // the amount: count or fill_fraction (one diameter, as ever), or mass_kg, ball_filling_fraction, interstitial_filling
    const std::vector<std::string> amounts = {"count", "fill_fraction", "mass_kg", "ball_filling_fraction", "interstitial_filling"};
    std::vector<std::string> given;
    for (const auto& a : amounts)
      if (m.contains(a)) given.push_back(a);
    if (given.size() > 1) {
      r.problem(m.get(given[1]), p + given[1], "give one amount of the class, not " + join(given, " and ") + " (allowed: one of " + join(amounts) + ")");
    } else if (given.size() == 1 && given[0] != "count" && given[0] != "fill_fraction") {
      const std::string& a = given[0];
      if (a == "ball_filling_fraction" && mc.is_ore())
        r.problem(m.get(a), p + a, "is for balls; give ore as interstitial_filling or mass_kg");
      else if (a == "interstitial_filling" && !mc.is_ore())
        r.problem(m.get(a), p + a, "is for ore (kind = \"ore\"); give balls as ball_filling_fraction, mass_kg, count or fill_fraction");
      if (a == "mass_kg") mc.mass_kg = r.number(m, p, a, true);
      else if (a == "ball_filling_fraction") mc.ball_filling_fraction = r.number(m, p, a, true);
      else mc.interstitial_filling = r.number(m, p, a, true);
    } else if (m.contains("size_distribution_mm")) {
      const std::string what = "a size distribution is given by its mass: mass_kg, ball_filling_fraction (balls) or interstitial_filling (ore)";
      if (given.empty()) r.problems.push_back(r.file() + ": " + p + "mass_kg: missing required key (" + what + ")");
      else r.problem(m.get(given[0]), p + given[0], what);
    } else if (r.exactly_one(m, p, "count", "fill_fraction")) {
      if (m.contains("count")) {
        // 0 leaves the class out (e.g. seed 000 Table 3's "big balls only" setups, --set media.small.count=0)
        if (auto k = r.integer(m, p, "count", true)) mc.count = static_cast<int>(*k);
      } else {
        mc.fill_fraction = r.number(m, p, "fill_fraction", true);
      }
    }
    mc.material = r.string(m, p, "material", true).value_or("");
    c.media.push_back(mc);
  }
}

void read_contact(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "contact", "", false);
  if (!t) return;
  const std::string p = "contact.";
  r.reject_unknown(*t, p, section_fields("contact"));
  c.contact.model = r.string(*t, p, "model", false).value_or("hertz_mindlin");
  c.contact.rolling_friction = r.boolean(*t, p, "rolling_friction").value_or(true);
}

void read_run(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "run", "", false);
  if (!t) return;
  const std::string p = "run.";
  r.reject_unknown(*t, p, section_fields("run"));
  RunSpec& R = c.run;
  R.settings.spinup_revolutions = r.number(*t, p, "spinup_revolutions", false).value_or(R.settings.spinup_revolutions);
  R.settings.measured_revolutions = r.number(*t, p, "measured_revolutions", false).value_or(R.settings.measured_revolutions);
  R.settings.timestep_s = r.number(*t, p, "timestep_s", false).value_or(0.0);  // 0: automatic
  R.settings.timestep_fraction = r.number(*t, p, "timestep_safety_factor", false).value_or(R.settings.timestep_fraction);
  // TOML integers are signed 64-bit: a file reaches 0 .. 2^63-1 (a search sets the full 64-bit range directly)
  R.seed = static_cast<std::uint64_t>(
      r.integer(*t, p, "seed", false).value_or(static_cast<long long>(R.seed)));
  R.settings.threads = static_cast<int>(r.integer(*t, p, "threads", false).value_or(R.settings.threads));
  R.settings.samples_per_revolution = static_cast<int>(r.integer(*t, p, "samples_per_revolution", false).value_or(R.settings.samples_per_revolution));
  R.settings.overlap_limit_fraction = r.number(*t, p, "overlap_limit_fraction", false).value_or(R.settings.overlap_limit_fraction);
  R.settings.settle_max_s = r.number(*t, p, "settle_max_s", false).value_or(R.settings.settle_max_s);
  R.settings.settle_kinetic_energy_fraction =
      r.number(*t, p, "settle_kinetic_energy_fraction", false).value_or(R.settings.settle_kinetic_energy_fraction);
  R.max_particle_steps = r.number(*t, p, "max_particle_steps", false).value_or(R.max_particle_steps);
  R.energy_balance_tolerance = r.number(*t, p, "energy_balance_tolerance", false).value_or(R.energy_balance_tolerance);
  R.allow_energy_mismatch = r.boolean(*t, p, "allow_energy_mismatch").value_or(R.allow_energy_mismatch);
  R.target_relative_stderr = r.number(*t, p, "target_relative_stderr", false).value_or(0.0);
  for (const std::string& field : section_fields("run"))
    if (const Node* n = t->get(field)) R.key_where[p + field] = r.where(n, p + field);
  // The adaptive window runs whole revolutions (dem/simulate.hpp): a maximum under one would measure none.
  if (R.target_relative_stderr > 0 && R.settings.measured_revolutions < 1)
    r.problem(t->get("measured_revolutions") ? t->get("measured_revolutions") : t->get("target_relative_stderr"), p + "measured_revolutions",
              "with run.target_relative_stderr the window runs whole revolutions: the maximum must be at least 1 (got " +
                  fmt_double(R.settings.measured_revolutions) + ")");
  if (R.settings.timestep_fraction > 0.35)
    r.warning(t->get("timestep_safety_factor"), p + "timestep_safety_factor",
              "above 0.35 of the critical time step; results may depend on the step (got " + fmt_double(R.settings.timestep_fraction) + ")");
}

void read_ore(Reader& r, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "ore", "", false);
  if (!t) return;
  const std::string p = "ore.";
  c.ore_given = true;
  const std::size_t problems_before = r.problems.size();
  r.reject_unknown(*t, p, section_fields("ore"));
  objectives::grinding::Ore& o = c.ore;
  o.A_percent = r.number(*t, p, "A", false).value_or(o.A_percent);
  o.b_t_kWh = r.number(*t, p, "b", false).value_or(o.b_t_kWh);
  o.density_kg_m3 = r.number(*t, p, "density_kg_m3", false).value_or(o.density_kg_m3);
  o.top_size_m = r.number(*t, p, "top_size_mm", false).value_or(o.top_size_m * 1e3) * 1e-3;
  o.classes = static_cast<int>(r.integer(*t, p, "size_classes", false).value_or(o.classes));
  const std::string form = r.string(*t, p, "feed_form", false).value_or("rosin_rammler");
  o.feed.form = form == "gaudin_schuhmann" ? objectives::grinding::Feed::Form::gaudin_schuhmann : objectives::grinding::Feed::Form::rosin_rammler;
  o.feed.F80_m = r.number(*t, p, "feed_F80_mm", false).value_or(o.feed.F80_m * 1e3) * 1e-3;
  o.feed.modulus = r.number(*t, p, "feed_modulus", false).value_or(o.feed.modulus);
  const std::string family = r.string(*t, p, "breakage_function", false).value_or("t10_rosin_rammler");
  const bool austin = family == "austin";
  o.appearance.family = austin ? objectives::grinding::Appearance::Family::austin : objectives::grinding::Appearance::Family::rosin_rammler;
  // Austin's coarse exponent is typically 2.5-5 (Austin, Klimpel & Luckie 1984, recalled): 3 when not given
  o.appearance.beta = r.number(*t, p, "breakage_beta", false).value_or(austin ? 3.0 : o.appearance.beta);
  for (const char* k : {"breakage_phi", "breakage_gamma"})
    if (!austin && t->get(k)) r.warning(t->get(k), p + k, "used by breakage_function = \"austin\" only: ignored (got breakage_function = \"" + family + "\")");
  o.appearance.phi = r.number(*t, p, "breakage_phi", false).value_or(o.appearance.phi);
  o.appearance.gamma = r.number(*t, p, "breakage_gamma", false).value_or(o.appearance.gamma);
  const std::string probability = r.string(*t, p, "breakage_probability", false).value_or("t10");
  const bool fracture = probability == "fracture_energy";
  o.breakage_probability = fracture ? objectives::grinding::Ore::BreakageProbability::fracture_energy : objectives::grinding::Ore::BreakageProbability::t10;
  for (const char* k : {"fracture_e_inf_J_kg", "fracture_d0_mm", "fracture_phi", "fracture_sigma", "fracture_max_ratio", "fracture_b_prime"})
    if (!fracture && t->get(k))
      r.warning(t->get(k), p + k, "used by breakage_probability = \"fracture_energy\" only: ignored (got breakage_probability = \"" + probability + "\")");
  if (fracture && t->get("b"))
    r.warning(t->get("b"), p + "b", "the JK slope is not used by breakage_probability = \"fracture_energy\" (its t10 slope is fracture_b_prime): ignored");
  objectives::grinding::FractureEnergy& fe = o.fracture;
  fe.e_inf_J_kg = r.number(*t, p, "fracture_e_inf_J_kg", false).value_or(fe.e_inf_J_kg);
  fe.d0_m = r.number(*t, p, "fracture_d0_mm", false).value_or(fe.d0_m * 1e3) * 1e-3;
  fe.phi = r.number(*t, p, "fracture_phi", false).value_or(fe.phi);
  fe.sigma = r.number(*t, p, "fracture_sigma", false).value_or(fe.sigma);
  fe.max_ratio = r.number(*t, p, "fracture_max_ratio", false).value_or(fe.max_ratio);
  fe.b_prime = r.number(*t, p, "fracture_b_prime", false).value_or(fe.b_prime);
  o.target_P80_m = r.number(*t, p, "target_P80_um", false).value_or(o.target_P80_m * 1e6) * 1e-6;
  o.product_size_m = r.number(*t, p, "product_size_um", false).value_or(o.product_size_m * 1e6) * 1e-6;
  o.interstitial_filling = r.number(*t, p, "interstitial_filling", false).value_or(o.interstitial_filling);
  o.monolayer_packing = r.number(*t, p, "monolayer_packing", false).value_or(o.monolayer_packing);
  o.max_time_s = r.number(*t, p, "max_grind_time_h", false).value_or(o.max_time_s / 3600) * 3600;
  const std::string grind = r.string(*t, p, "grind", false).value_or("batch");
  o.grind = grind == "continuous" ? objectives::grinding::Ore::Grind::continuous : objectives::grinding::Ore::Grind::batch;
  o.feed_rate_t_h = r.number(*t, p, "feed_rate_t_h", false).value_or(0.0);
  if (grind != "continuous" && t->get("feed_rate_t_h"))
    r.warning(t->get("feed_rate_t_h"), p + "feed_rate_t_h", "used by grind = \"continuous\" only: ignored (got grind = \"" + grind + "\")");
  if (r.problems.size() != problems_before) return;
  // the cross-checks (feed inside the classes, target finer than the feed) point at the table
  for (const std::string& problem : objectives::grinding::ore_problems(o)) r.problems.push_back(r.where(t, "ore") + ": " + problem);
}

/// Levenshtein distance (insertions, deletions, substitutions), for "did you mean".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// Every key a design variable may name, as --set takes it: the fixed tables' keys, and those of each material,
/// lifter row (lifters.NAME.key) and media class the config defines (media by name and by index).
std::vector<std::string> design_keys(const MillSpec& c) {
  std::vector<std::string> keys;
  for (const auto& k : section_fields("mill")) keys.push_back("mill." + k);
  for (const LiftersSpec& row : c.lifter_rows)
    for (const auto& k : section_fields("lifters")) keys.push_back(lifter_key(row, k));
  for (const auto& [name, _] : c.materials)
    for (const auto& k : section_fields("materials.*")) keys.push_back("materials." + name + "." + k);
  // every pair of defined materials as "A/B" in name order, and the rows as the file spells them
  std::set<std::string> pairs;
  for (auto a = c.materials.begin(); a != c.materials.end(); ++a)
    for (auto b = a; b != c.materials.end(); ++b) pairs.insert(a->first + "/" + b->first);
  for (const InteractionSpec& row : c.interactions) pairs.insert(row.material_a + "/" + row.material_b);
  for (const auto& pair : pairs)
    for (const auto& k : section_fields("interactions.*")) keys.push_back("interactions." + pair + "." + k);
  for (std::size_t i = 0; i < c.media.size(); ++i)
    for (const auto& k : section_fields("media.*")) {
      if (k == "name") continue;
      keys.push_back("media." + c.media[i].name + "." + k);
      keys.push_back("media." + std::to_string(i) + "." + k);
    }
  for (const auto& k : section_fields("contact")) keys.push_back("contact." + k);
  for (const auto& k : section_fields("run")) keys.push_back("run." + k);
  for (const auto& k : section_fields("ore")) keys.push_back("ore." + k);
  return keys;
}

/// Checks that a design variable names a real key: a misspelt one would make every design fail to load, or
/// (for a table the reader does not check) be silently ignored, only once the search runs.
bool check_design_key(Reader& r, const Node& v, const std::string& vkey, const std::string& key, const MillSpec& c) {
  const std::vector<std::string> keys = design_keys(c);
  if (std::find(keys.begin(), keys.end(), key) != keys.end()) return true;
  std::vector<std::string> near;
  std::size_t best = 3;  // a near miss: at most 2 edits
  for (const auto& k : keys) {
    const std::size_t d = edit_distance(key, k);
    if (d < best) best = d, near.clear();
    if (d == best) near.push_back("\"" + k + "\"");
  }
  std::string what = "unknown design key \"" + key + "\"";
  if (!near.empty()) {
    what += " (did you mean " + join(near, " or ") + "?)";
  } else {
    const std::string section = key.substr(0, key.find('.') + 1);
    std::vector<std::string> same;
    for (const auto& k : keys)
      if (k.rfind(section, 0) == 0 && (section != "media." || !std::isdigit(static_cast<unsigned char>(k[6])))) same.push_back(k);
    what += same.empty() ? " (allowed: keys of [mill], [lifters] (or [[lifters]] rows as lifters.NAME.key), [materials.NAME], "
                           "[[media]] as media.NAME.key, [interactions.\"A/B\"] as interactions.A/B.key, [contact], [run])"
                         : " (allowed: " + join(same) + ")";
  }
  r.problem(&v, vkey, what);
  return false;
}

/// An objective name of the user's own (an outside simulation's): letters, digits and _, not starting with a digit.
bool is_free_objective_name(const std::string& name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; });
}

void read_search(Reader& r, const SpecSource& source, const Node& doc, MillSpec& c) {
  const Node* t = r.table(doc, "search", "", false);
  if (!t) return;
  const std::string p = "search.";
  SearchSpec& S = c.search;
  // an outside simulation computes what it is asked for: its objectives may have names of the user's own
  const bool external = t->contains("evaluator");
  S.initial_designs = static_cast<int>(r.integer(*t, p, "initial_designs", false, 1, 10000).value_or(S.initial_designs));
  S.batch = static_cast<int>(r.integer(*t, p, "batch", false, 1, 256).value_or(S.batch));
  S.budget = static_cast<int>(r.integer(*t, p, "budget", false, 1, 100000).value_or(S.budget));
  std::vector<std::string> objective_names;
  for (const auto& [n, _] : known_objectives()) objective_names.push_back(n);
  for (auto&& [k, v] : *t->as_table()) {
    const std::string& key = k;
    if (key == "initial_designs" || key == "batch" || key == "budget") continue;
    if (key == "evaluator") {
      S.evaluator = read_evaluator_table(source, v, r.problems);
      continue;
    }
    if (key == "fidelities") {
      if (external) r.problem(&v, p + key, "an outside command ([search.evaluator]) is given no fidelity level: remove one of the two");
      else S.fidelities = read_fidelities(source, v, r.problems, r.warnings, S.fidelity_rule, S.cheap_cpu_share_max);
      continue;
    }
    if (key == "units") {
      if (!v.is_table()) {
        r.problem(&v, p + key, "must be a table of objective name = \"unit\" (got " + v.type_name() + " " + v.shown() + ")");
        continue;
      }
      for (auto&& [name, u] : *v.as_table()) {
        if (!u.is_string()) r.problem(&u, p + key + "." + name, "must be a string (got " + u.type_name() + " " + u.shown() + ")");
        else S.units[name] = *u.as_string();
      }
      continue;
    }
    if (key == "target_relative_stderr") {
      // a number for every searched objective, or { name = target, ... } for the objectives it names
      auto target = [&](const Node& e, const std::string& what) -> std::optional<double> {
        const std::optional<double> x = e.is_number() ? e.as_double() : std::nullopt;
        if (!x || !(*x > 0 && *x <= 1)) {
          r.problem(&e, what, "must be a relative standard error in (0, 1] (got " + e.shown() + ")");
          return std::nullopt;
        }
        return x;
      };
      if (v.is_table()) {
        for (auto&& [name, e] : *v.as_table()) {
          const std::string n = name;
          if (std::find(objective_names.begin(), objective_names.end(), n) == objective_names.end()) {
            r.problem(&e, p + key + "." + n, "unknown objective (allowed: " + join(objective_names) + ")");
            continue;
          }
          if (const auto x = target(e, p + key + "." + n)) S.objective_target_relative_stderr[n] = *x;
        }
      } else if (const auto x = target(v, p + key)) {
        S.target_relative_stderr = *x;
      }
      continue;
    }
    if (key == "reference_point") {
      const Array* arr = v.as_array();
      bool good = arr && !arr->empty();
      if (arr)
        for (const Node& e : *arr) good = good && e.is_number() && std::isfinite(*e.as_double());
      if (!good) {
        r.problem(&v, p + key, "must be a non-empty array of finite numbers, one per objective in its own unit (got " + v.shown() + ")");
        continue;
      }
      for (const Node& e : *arr) S.reference_point.push_back(*e.as_double());
      continue;
    }
    if (key == "objectives") {
      const Array* arr = v.as_array();
      if (!arr || arr->empty()) {
        r.problem(&v, p + key, "must be a non-empty array of \"name:min\" or \"name:max\" strings");
        continue;
      }
      for (const Node& e : *arr) {
        const std::string* s = e.as_string();
        const auto colon = s ? s->find(':') : std::string::npos;
        const std::string name = s ? s->substr(0, colon) : "";
        const std::string dir = (s && colon != std::string::npos) ? s->substr(colon + 1) : "";
        const bool known = std::find(objective_names.begin(), objective_names.end(), name) != objective_names.end();
        if (s && external && !known && (dir == "min" || dir == "max") && is_free_objective_name(name)) {
          S.objectives.push_back({name, dir == "max"});
          continue;
        }
        if (!s || !known || (dir != "min" && dir != "max")) {
          r.problem(&e, p + key, "bad objective (got " + e.shown() + "; allowed NAME:min or NAME:max with NAME one of " +
                                     join(objective_names) +
                                     (external ? ", or a name of the outside simulation's own: letters, digits and _" : "") + ")");
          continue;
        }
        // the grinding objectives grind an ore: without an [ore] table there is none (study/ore.cpp), and the
        // search would find out only after the first DEM run
        if (!external && objectives::find_objective(name)->needs_ore && !c.ore_given) {
          r.problem(&e, p + key, "objective " + name + " needs an [ore] table (the ore the grinding model breaks; defaults in "
                                 "docs/config.md), and the config has none (got " + e.shown() + ")");
          continue;
        }
        S.objectives.push_back({name, dir == "max"});
      }
      continue;
    }
    // A design variable: "section.key" = { min, max } (integer bounds make it an integer) or [choices].
    const std::string vkey = p + "\"" + key + "\"";
    if (key.find('.') == std::string::npos) {
      r.problem(&v, p + key, "unknown key (known: objectives, reference_point, initial_designs, batch, budget, target_relative_stderr, units, evaluator, fidelities, or a quoted design key "
                             "such as \"lifters.height_m\")");
      continue;
    }
    if (!check_design_key(r, v, vkey, key, c)) continue;
    SearchVariable var;
    var.key = key;
    if (const Node* range = v.is_table() ? &v : nullptr) {
      r.reject_unknown(*range, vkey + ".", {"min", "max"});
      const Node* lo = range->get("min");
      const Node* hi = range->get("max");
      if (!lo || !hi || !lo->is_number() || !hi->is_number()) {
        r.problem(&v, vkey, "a range needs numeric min and max, e.g. { min = 4, max = 12 }");
        continue;
      }
      var.kind = (lo->is_integer() && hi->is_integer()) ? SearchVariable::Kind::integer : SearchVariable::Kind::continuous;
      const std::optional<double> lo_x = lo->as_double(), hi_x = hi->as_double();
      if (!lo_x || !hi_x) {
        r.problem(lo_x ? hi : lo, vkey + (lo_x ? ".max" : ".min"), inexact_integer_message(lo_x ? *hi : *lo));
        continue;
      }
      if (!std::isfinite(*lo_x) || !std::isfinite(*hi_x)) {
        r.problem(&v, vkey, "a range needs finite min and max (got min = " + lo->literal() + ", max = " + hi->literal() + ")");
        continue;
      }
      var.min = *lo_x;
      var.max = *hi_x;
      if (!(var.min < var.max)) {
        r.problem(&v, vkey, "min must be below max (got min = " + fmt_double(var.min) + ", max = " + fmt_double(var.max) + ")");
        continue;
      }
    } else if (const Array* choices = v.as_array()) {
      var.kind = SearchVariable::Kind::categorical;
      for (const Node& e : *choices) {
        var.choices.push_back(e.literal());
        var.choice_values.push_back(Node(e.value()));
      }
      if (var.choices.size() < 2) {
        r.problem(&v, vkey, "a list of choices needs at least two entries");
        continue;
      }
    } else {
      r.problem(&v, vkey, "must be a range { min = ..., max = ... } or a list of choices (got " + v.type_name() + ")");
      continue;
    }
    S.variables.push_back(var);
  }
  // a unit is for an objective the search has, and one liftopt knows keeps its own
  for (const auto& [name, unit] : S.units) {
    const Node* at = t->get("units") ? t->get("units")->get(name) : nullptr;
    const auto known = std::find_if(known_objectives().begin(), known_objectives().end(), [&](auto& o) { return o.first == name; });
    if (std::none_of(S.objectives.begin(), S.objectives.end(), [&](const ObjectiveSpec& o) { return o.name == name; }))
      r.problem(at, p + "units." + name, "not a searched objective (got \"" + unit + "\")");
    else if (known != known_objectives().end() && known->second != unit)
      r.problem(at, p + "units." + name, "liftopt's objective " + name + " is in " + known->second + " (got \"" + unit +
                                           "\"; leave it out)");
  }
  // a per-objective precision is for an objective the search has (a misspelt or dropped one would be ignored)
  for (const auto& [name, _] : S.objective_target_relative_stderr)
    if (std::none_of(S.objectives.begin(), S.objectives.end(), [&](const ObjectiveSpec& o) { return o.name == name; })) {
      std::vector<std::string> searched;
      for (const ObjectiveSpec& o : S.objectives) searched.push_back(o.name);
      const Node* table = t->get("target_relative_stderr");
      r.problem(table ? table->get(name) : nullptr, p + "target_relative_stderr." + name,
                "not a searched objective (searched: " + (searched.empty() ? std::string("none") : join(searched)) + ")");
    }
}

void cross_check(Reader& r, MillSpec& c) {
  auto need_material = [&](const std::string& key, const std::string& name) {
    if (!name.empty() && !c.materials.count(name)) {
      std::vector<std::string> known;
      for (const auto& [n, _] : c.materials) known.push_back(n);
      r.problems.push_back(r.file() + ": " + key + ": unknown material \"" + name + "\" (defined: " + join(known) + ")");
      return false;
    }
    return !name.empty();
  };
  std::set<std::string> used;
  if (need_material("mill.shell_material", c.mill.shell_material)) used.insert(c.mill.shell_material);
  if (!c.mill.periodic_axial && need_material("mill.lid_material", c.mill.lid_material)) used.insert(c.mill.lid_material);
  for (const LiftersSpec& row : c.lifter_rows)
    if (row.count > 0 && need_material(lifter_key(row, "material"), row.material)) used.insert(row.material);
  for (std::size_t i = 0; i < c.media.size(); ++i)
    if (need_material("media[" + std::to_string(i) + "].material", c.media[i].material)) used.insert(c.media[i].material);

  // Each used material must carry the parameters of the chosen contact model.
  for (const auto& name : used) {
    const MaterialSpec& m = c.materials.at(name);
    const std::string p = "materials." + name + ".";
    if (c.contact.model == "linear") {
      if (!m.kn_N_m) r.problems.push_back(r.file() + ": " + p + "kn_N_m: missing (required by contact.model = \"linear\")");
      if (!m.ks_N_m) r.problems.push_back(r.file() + ": " + p + "ks_N_m: missing (required by contact.model = \"linear\")");
    } else {
      if (!m.youngs_modulus_Pa) r.problems.push_back(r.file() + ": " + p + "youngs_modulus_Pa: missing (or shear_modulus_Pa; required by contact.model = \"hertz_mindlin\")");
      if (!m.poisson_ratio) r.problems.push_back(r.file() + ": " + p + "poisson_ratio: missing (required by contact.model = \"hertz_mindlin\")");
    }
  }

  for (std::size_t i = 0; i < c.media.size(); ++i)
    if (c.media[i].interstitial_filling && !(ball_bed_filling(c) > 0))
      r.problems.push_back(r.file() + ": media[" + std::to_string(i) + "].interstitial_filling: there is no ball bed for the ore to fill "
                           "(give a class of balls, or the ore's mass_kg)");
  // The collision spectra tell ore from balls by material alone (objectives/grinding/breakage_rates.hpp): a material
  // of both would make every collision of it a ball nip and an ore hit at once. Only a grind reads them.
  if (c.ore_given)
    for (std::size_t i = 0; i < c.media.size(); ++i)
      for (std::size_t k = 0; k < i; ++k)
        if (c.media[i].material == c.media[k].material && c.media[i].is_ore() != c.media[k].is_ore()) {
          const std::size_t ore = c.media[i].is_ore() ? i : k, balls = c.media[i].is_ore() ? k : i;
          r.problems.push_back(r.file() + ": media[" + std::to_string(ore) + "].material: \"" + c.media[ore].material +
                               "\" is also the material of the balls of media[" + std::to_string(balls) +
                               "] (allowed: ore media of a material no balls are made of; the grinding model of [ore] "
                               "tells ore from balls by material: give the ore its own [materials.NAME])");
        }
  for (const ChargeSize& s : resolve_charge(c)) {
    const std::string size = "media[" + std::to_string(s.media_index) + "]: " + fmt_double(s.diameter_m * 1e3) + " mm";
    if (s.count_asked > 0)
      r.problems.push_back(r.file() + ": " + size + ": the amount given makes " + fmt_double(s.count_asked) +
                           " spheres of this size (allowed: at most " + fmt_double(max_balls_per_size) +
                           " per size; give a coarser size or a smaller amount)");
    else if (s.count == 0 && s.fraction_requested > 0 && s.target_mass_kg > 0)
      r.warnings.push_back(r.file() + ": warning: " + size + ": its share " + fmt_double(100 * s.fraction_requested) +
                           " % rounds to no ball (the class's mass goes to its larger sizes)");
  }
  if (!c.media.empty() && std::all_of(c.media.begin(), c.media.end(), [](const MediaSpec& m) { return m.count && *m.count == 0; }))
    r.problems.push_back(r.file() + ": media: every class has count = 0; the mill needs at least one ball");

  // Resolve the speed both ways; the critical speed uses the largest ball (Nc = 42.3 / sqrt(D - d)).
  const double d = c.largest_ball_diameter_m();
  if (c.mill.diameter_m > 0 && d > 0) {
    if (d >= c.mill.diameter_m / 2) {
      r.problems.push_back(r.file() + ": media: the largest ball (" + fmt_double(d) + " m) must be smaller than the mill radius (" +
                           fmt_double(c.mill.diameter_m / 2) + " m)");
      return;
    }
    const double nc = core::critical_speed_rpm(c.mill.diameter_m, d);
    if (c.mill.speed_rpm > 0) c.mill.speed_fraction_critical = c.mill.speed_rpm / nc;
    else c.mill.speed_rpm = c.mill.speed_fraction_critical * nc;
    if (c.mill.speed_fraction_critical > 1.0)
      r.warnings.push_back(r.file() + ": warning: mill speed " + fmt_double(c.mill.speed_rpm) + " rpm is above the critical speed " +
                           fmt_double(nc) + " rpm: the charge will centrifuge");
  }
  // The pitch floor. The wall query finds a helical bar's nearest slice by Newton's method on
  // f(s) = D(s)^2 + s^2, which is unimodal for every ball (|D| up to its diameter d) only while (2 pi / p)^2 R d
  // < 1 (geometry/validity.cpp); below |p| = 2 pi sqrt(R d) wall distances may be wrong. The floor also bounds
  // the mesh, whose rings grow with the turns L / p: a pitch of 1e-9 m overflowed their count (the straight
  // mill's STL came out), 1e-5 m took 2.4 GB.
  for (const LiftersSpec& row : c.lifter_rows) {
    if (row.count > 0 && std::isfinite(row.helical_pitch_m) && d > 0 && c.mill.diameter_m > 0) {
      const double floor_m = 2 * core::pi * std::sqrt(c.mill.diameter_m / 2 * d);
      if (!(std::abs(row.helical_pitch_m) > floor_m))
        r.problem(nullptr, lifter_key(row, "helical_pitch_m"),
                  "[helical_pitch_too_short] |pitch| = " + fmt_double(std::abs(row.helical_pitch_m)) +
                      " m twists too fast for the wall query (allowed: |pitch| > 2 pi sqrt(R d) = " + fmt_double(floor_m) +
                      " m for R = " + fmt_double(c.mill.diameter_m / 2) + " m and the largest ball d = " + fmt_double(d) +
                      " m; omit the key or give inf for straight lifters)");
    }
    if (row.count > 0) {
      const std::string at = row.name.empty() ? "lifters" : "lifters." + row.name;
      for (const auto& problem : geometry::profile_problems(row.shape)) r.problems.push_back(r.file() + ": " + at + ": " + problem);
    }
  }
}

/// An adaptive run length the stop rule can never use, whatever the lifters, is refused before any DEM time with
/// the key's position (study/evaluation.hpp: unreachable_stop_targets). What depends on the lifter counts is
/// checked by the commands that run this config as it is (check_stop_targets_reachable), not here: a search's
/// designs are read here too, with counts of their own.
void check_stop_reach(Reader& r, const Node& doc, const MillSpec& c, const std::string& fidelity_level) {
  const Node* run = doc.get("run");
  const auto where = [&](const std::string& key) {
    const std::string field = key.substr(key.find('.') + 1);
    return r.where(run && run->is_table() ? run->get(field) : nullptr, key);
  };
  for (const std::string& p : unreachable_stop_targets(c, /*lifters_vary=*/true, where, fidelity_level)) r.problems.push_back(p);
}

}  // namespace

MillSpec read_spec(const SpecSource& source) {
  Reader r(source.file, source.set_by);
  const Node& doc = source.document;
  r.reject_unknown(doc, "", {"mill", "lifters", "media", "materials", "interactions", "contact", "run", "ore", "search"});
  MillSpec c;
  c.path = source.file;
  read_materials(r, doc, c);
  read_mill(r, doc, c);
  read_lifters(r, doc, c);
  read_media(r, doc, c);
  read_contact(r, doc, c);
  read_interactions(r, doc, c);
  read_run(r, doc, c);
  read_ore(r, doc, c);
  read_search(r, source, doc, c);
  if (r.problems.empty()) cross_check(r, c);
  if (r.problems.empty()) check_stop_reach(r, doc, c, source.fidelity_level);
  if (!r.problems.empty()) throw core::InputError(r.problems);
  c.warnings = r.warnings;
  return c;
}

MillSpec read_spec_with(const SpecSource& base, const std::vector<KeyValue>& values, const std::string& set_by) {
  if (values.empty()) return read_spec(base);
  SpecSource source = base;
  for (const KeyValue& v : values) set_value(source, v.key, v.value, set_by + " " + v.text());
  return read_spec(source);
}

}  // namespace liftopt::study
