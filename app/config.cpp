#include "app/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "core/text.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace liftopt::app {
namespace {

using study::SearchVariable;
using study::bed_porosity;

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string fmt_double(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

/// A TOML value as TOML text (the form --set takes), e.g. 2.0, "rectangular", inf.
std::string literal(const toml::node& n) {
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

/// Shows a TOML value the way the user wrote it, for "got X" in messages.
std::string show(const toml::node& n) {
  if (auto s = n.as_string()) return "\"" + s->get() + "\"";
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  return literal(n);
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date/time";
  }
}

/// The largest integer a double holds exactly (2^53): a TOML integer beyond it cannot be read as a number
/// without silently changing its value.
constexpr long long kMaxExactInteger = 9007199254740992LL;

/// A TOML number as a double; nullopt for an integer beyond +-2^53 (toml++ refuses that lossy conversion).
std::optional<double> as_double(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) {
    const long long x = i->get();
    if (x > kMaxExactInteger || x < -kMaxExactInteger) return std::nullopt;
    return static_cast<double>(x);
  }
  return std::nullopt;
}

/// "got X; allowed ..." for an integer beyond +-2^53 where a number is read.
std::string inexact_integer_message(const toml::node& n) {
  return "integer out of range for a number (got " + literal(n) + "; allowed: integers within +-2^53 = +-" +
         std::to_string(kMaxExactInteger) + ", or a decimal such as 1.5e16)";
}

/// Collects problems while reading one file; every message carries its position.
class Reader {
 public:
  Reader(std::string file, std::map<std::string, std::string> override_origin)
      : file_(std::move(file)), override_origin_(std::move(override_origin)) {}

  std::string where(const toml::node* n, const std::string& key) const {
    if (auto it = override_origin_.find(key); it != override_origin_.end()) return "--set " + it->second;
    if (n && n->source().begin.line > 0)
      return file_ + ":" + std::to_string(n->source().begin.line) + ":" + std::to_string(n->source().begin.column);
    return file_;
  }
  void problem(const toml::node* n, const std::string& key, const std::string& what) {
    problems.push_back(where(n, key) + ": " + key + ": " + what);
  }
  void warning(const toml::node* n, const std::string& key, const std::string& what) {
    warnings.push_back(where(n, key) + ": warning: " + key + ": " + what);
  }

  /// Unknown keys are errors: a typo can waste hours of DEM time. The message points at the key itself.
  void reject_unknown(const toml::table& t, const std::string& prefix, const std::vector<std::string>& known) {
    for (auto&& [k, v] : t) {
      const std::string key(k.str());
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const std::string full = prefix + key, what = "unknown key (known: " + join(known) + ")";
      if (override_origin_.count(full) || k.source().begin.line == 0) problem(&v, full, what);
      else
        problems.push_back(file_ + ":" + std::to_string(k.source().begin.line) + ":" +
                           std::to_string(k.source().begin.column) + ": " + full + ": " + what);
    }
  }

  const toml::table* table(const toml::table& parent, const std::string& name, const std::string& prefix,
                           bool required) {
    const toml::node* n = parent.get(name);
    if (!n) {
      if (required) problems.push_back(file_ + ": [" + prefix + name + "]: missing required table");
      return nullptr;
    }
    if (!n->is_table()) {
      problem(n, prefix + name, "must be a table (got " + type_name(*n) + ")");
      return nullptr;
    }
    return n->as_table();
  }

  /// A number in [lo, hi] (open ends when lo_open/hi_open). Integers are accepted where numbers are.
  std::optional<double> number(const toml::table& t, const std::string& prefix, const std::string& key,
                               bool required, double lo, double hi, bool lo_open = false, bool hi_open = false,
                               const std::string& unit = "") {
    const toml::node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key" + (unit.empty() ? "" : " [" + unit + "]"));
      return std::nullopt;
    }
    if (!n->is_number()) {
      problem(n, full, "must be a number (got " + type_name(*n) + " " + show(*n) + ")");
      return std::nullopt;
    }
    const std::optional<double> exact = as_double(*n);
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
      problem(n, full, "out of range (got " + show(*n) + "; allowed " + allowed + (unit.empty() ? "" : " " + unit) + ")");
      return std::nullopt;
    }
    return x;
  }

  std::optional<long long> integer(const toml::table& t, const std::string& prefix, const std::string& key,
                                   bool required, long long lo, long long hi) {
    const toml::node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key");
      return std::nullopt;
    }
    if (!n->is_integer()) {
      problem(n, full, "must be an integer (got " + type_name(*n) + " " + show(*n) + ")");
      return std::nullopt;
    }
    const long long x = n->value<long long>().value();
    if (x < lo || x > hi) {
      problem(n, full, "out of range (got " + show(*n) + "; allowed " + std::to_string(lo) + " to " + std::to_string(hi) + ")");
      return std::nullopt;
    }
    return x;
  }

  std::optional<std::string> string(const toml::table& t, const std::string& prefix, const std::string& key,
                                    bool required, const std::vector<std::string>& choices = {}) {
    const toml::node* n = t.get(key);
    const std::string full = prefix + key;
    if (!n) {
      if (required) problems.push_back(file_ + ": " + full + ": missing required key");
      return std::nullopt;
    }
    if (!n->is_string()) {
      problem(n, full, "must be a string (got " + type_name(*n) + " " + show(*n) + ")");
      return std::nullopt;
    }
    std::string s = n->value<std::string>().value();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end()) {
      problem(n, full, "unknown value (got \"" + s + "\"; allowed: " + join(choices) + ")");
      return std::nullopt;
    }
    return s;
  }

  std::optional<bool> boolean(const toml::table& t, const std::string& prefix, const std::string& key) {
    const toml::node* n = t.get(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) {
      problem(n, prefix + key, "must be true or false (got " + type_name(*n) + " " + show(*n) + ")");
      return std::nullopt;
    }
    return n->value<bool>().value();
  }

  /// Exactly one of two alternative keys.
  bool exactly_one(const toml::table& t, const std::string& prefix, const std::string& a, const std::string& b) {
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
  std::vector<std::string> problems, warnings;

 private:
  std::string file_;
  std::map<std::string, std::string> override_origin_;
};

// ---------------------------------------------------------------------------------------------------------
// Overrides (--set section.key=value)

toml::table parse_override_value(const std::string& spec, const std::string& text) {
  try {
    return toml::parse("v = " + text);
  } catch (const toml::parse_error& e) {
    // Something that starts like a number and is not one (-1e400, 1e, 0x) is a mistyped number, not a word.
    const auto first = text.find_first_not_of(" \t");
    const char c = first == std::string::npos ? ' ' : text[first];
    if (std::isdigit(static_cast<unsigned char>(c)) || ((c == '-' || c == '+' || c == '.') && first + 1 < text.size() &&
                                                        std::isdigit(static_cast<unsigned char>(text[first + 1]))))
      throw core::InputError("--set " + spec + ": " + text + " is not a TOML number (" + std::string(e.description()) +
                             "; allowed: a finite number within +-1.8e308, an integer within +-2^63, inf, nan)");
    toml::table t;
    t.insert("v", text);  // a bare word: take it as a string, e.g. --set lifters.profile=trapezoidal
    return t;
  }
}

/// Applies one override into the document; returns the canonical key path it set.
std::string apply_override(toml::table& doc, const std::string& spec) {
  // A newline would end the TOML value early and silently drop what follows it; a tab or other control
  // character is never part of a key or a value the reader accepts.
  for (std::size_t i = 0; i < spec.size(); ++i) {
    const auto b = static_cast<unsigned char>(spec[i]);
    if (b < 0x20 || b == 0x7F)
      throw core::InputError("--set " + core::printable(spec) + ": control character " + core::printable(spec.substr(i, 1)) +
                             " at position " + std::to_string(i + 1) +
                             " (allowed: one line of printable text, e.g. --set lifters.count=8)");
  }
  if (const std::size_t bad = core::invalid_utf8_at(spec); bad != std::string::npos)
    throw core::InputError("--set " + core::printable(spec) + ": byte " + core::printable(spec.substr(bad, 1)) + " at position " +
                           std::to_string(bad + 1) + " is not UTF-8 (allowed: UTF-8 text)");
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw core::InputError("--set " + spec + ": expected section.key=value (e.g. --set lifters.count=8)");
  const std::string path = spec.substr(0, eq), value_text = spec.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  if (parts.size() < 2 || std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    throw core::InputError("--set " + spec + ": the key must be section.key (e.g. mill.speed_rpm, "
                           "materials.steel.friction, media.small.count)");

  toml::table value_doc = parse_override_value(spec, value_text);
  toml::node* value = value_doc.get("v");
  toml::table* t = &doc;
  std::string canonical;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string& p = parts[i];
    canonical += (canonical.empty() ? "" : ".") + p;
    toml::node* n = t->get(p);
    if (p == "media" && i == 0) {
      toml::array* arr = n ? n->as_array() : nullptr;
      if (!arr) throw core::InputError("--set " + spec + ": the config has no [[media]] entries to set");
      if (parts.size() != 3)
        throw core::InputError("--set " + spec + ": media keys are set as media.NAME.key or media.INDEX.key");
      const std::string& sel = parts[++i];
      toml::table* found = nullptr;
      std::size_t found_index = 0;
      for (std::size_t j = 0; j < arr->size(); ++j) {
        toml::table* m = arr->get(j)->as_table();
        if (!m) continue;
        auto name = m->get("name") ? m->get("name")->value<std::string>() : std::nullopt;
        if ((name && *name == sel) || sel == std::to_string(j)) found = m, found_index = j;
      }
      if (!found) throw core::InputError("--set " + spec + ": no [[media]] entry named or numbered '" + sel + "'");
      canonical = "media[" + std::to_string(found_index) + "]";  // the form the reader reports keys in
      t = found;
      continue;
    }
    if (!n) {
      t->insert(p, toml::table{});
      n = t->get(p);
    }
    if (!n->is_table()) throw core::InputError("--set " + spec + ": '" + canonical + "' is not a table");
    t = n->as_table();
  }
  const std::string& last = parts.back();
  canonical += "." + last;
  t->insert_or_assign(last, *value);
  return canonical;
}

// ---------------------------------------------------------------------------------------------------------

const std::vector<std::string> kMillKeys = {"diameter_m", "length_m", "speed_rpm", "speed_fraction_critical",
                                            "axial_boundary", "shell_material", "lid_material"};
const std::vector<std::string> kMaterialKeys = {"density_kg_m3", "kn_N_m", "ks_N_m", "youngs_modulus_Pa", "shear_modulus_Pa",
                                                "poisson_ratio", "restitution", "friction", "rolling_friction"};
const std::vector<std::string> kMediaKeys = {"name", "diameter_m", "count", "fill_fraction", "material"};
const std::vector<std::string> kContactKeys = {"model", "rolling_friction"};
const std::vector<std::string> kRunKeys = {"spinup_revolutions", "measured_revolutions", "timestep_s", "timestep_safety_factor",
                                           "seed", "threads", "samples_per_revolution", "overlap_limit_fraction",
                                           "settle_max_s", "max_particle_steps", "energy_balance_tolerance",
                                           "allow_energy_mismatch"};

const std::vector<std::string> kLifterCommon = {"count", "profile", "helical_pitch_m", "first_lifter_angle_deg",
                                                "material", "max_height_fraction_of_radius"};
const std::map<std::string, std::vector<std::string>> kProfileKeys = {
    {"rectangular", {"height_m", "width_m", "height_width_ratio"}},
    {"trapezoidal", {"height_m", "width_m", "height_width_ratio", "top_width_m", "face_angle_deg"}},
    {"triangular", {"height_m", "width_m", "height_width_ratio"}},
    {"ladder", {"height_m", "width_m", "height_width_ratio", "step_count"}},
    {"semicircle", {"height_m"}},
    {"tilted_roof", {"height_m", "width_m", "height_width_ratio", "base_height_m", "base_height_fraction", "tilted_height_m"}},
};

std::vector<std::string> all_lifter_keys() {
  std::vector<std::string> keys = kLifterCommon;
  for (const auto& [_, ks] : kProfileKeys)
    for (const auto& k : ks)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  return keys;
}

std::vector<std::string> names_of_profiles() {
  std::vector<std::string> v;
  for (auto n : geometry::profile_names()) v.emplace_back(n);
  return v;
}

void read_mill(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "mill", "", true);
  if (!t) return;
  const std::string p = "mill.";
  r.reject_unknown(*t, p, kMillKeys);
  c.mill.diameter_m = r.number(*t, p, "diameter_m", true, 0.02, 20, false, false, "m").value_or(0);
  c.mill.length_m = r.number(*t, p, "length_m", true, 0, 50, true, false, "m").value_or(0);
  if (r.exactly_one(*t, p, "speed_rpm", "speed_fraction_critical")) {
    if (t->contains("speed_rpm"))
      // 0 would be a mill at rest: no revolution ends, so the measured window would have no length
      c.mill.speed_rpm = r.number(*t, p, "speed_rpm", true, 0, 1000, true, false, "rpm").value_or(0);
    else
      c.mill.speed_fraction_critical = r.number(*t, p, "speed_fraction_critical", true, 0, 5, true).value_or(0);
  }
  c.mill.periodic_axial = r.string(*t, p, "axial_boundary", false, {"lids", "periodic"}).value_or("lids") == "periodic";
  c.mill.shell_material = r.string(*t, p, "shell_material", true).value_or("");
  c.mill.lid_material = r.string(*t, p, "lid_material", false).value_or(c.mill.shell_material);
}

void read_lifters(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "lifters", "", false);
  if (!t) return;
  const std::string p = "lifters.";
  r.reject_unknown(*t, p, all_lifter_keys());
  study::LiftersSpec& L = c.lifters;
  L.count = static_cast<int>(r.integer(*t, p, "count", true, 0, 360).value_or(0));
  if (const toml::node* n = t->get("helical_pitch_m"); n && n->is_floating_point() && std::isinf(*n->value<double>())) {
    L.helical_pitch_m = std::numeric_limits<double>::infinity();  // "inf" = straight, so a search can choose it
  } else if (auto pitch = r.number(*t, p, "helical_pitch_m", false, -1e6, 1e6)) {
    if (*pitch == 0) r.problem(t->get("helical_pitch_m"), p + "helical_pitch_m", "must not be 0 (got 0; omit the key for straight lifters)");
    else L.helical_pitch_m = *pitch;
  }
  L.first_lifter_angle_rad = core::deg_to_rad(r.number(*t, p, "first_lifter_angle_deg", false, -360, 360).value_or(0));
  L.max_height_fraction_of_radius = r.number(*t, p, "max_height_fraction_of_radius", false, 0, 1, true).value_or(0.25);
  const bool active = L.count > 0;
  L.material = r.string(*t, p, "material", active).value_or("");
  const auto profile = r.string(*t, p, "profile", active, names_of_profiles());
  if (!profile) return;
  L.profile = *profile;
  const auto& used = kProfileKeys.at(L.profile);
  for (const auto& k : all_lifter_keys()) {
    if (std::find(kLifterCommon.begin(), kLifterCommon.end(), k) != kLifterCommon.end()) continue;
    if (t->contains(k) && std::find(used.begin(), used.end(), k) == used.end()) {
      std::vector<std::string> users;
      for (const auto& [name, ks] : kProfileKeys)
        if (std::find(ks.begin(), ks.end(), k) != ks.end()) users.push_back(name);
      r.problem(t->get(k), p + k, "not used by profile '" + L.profile + "' (used by: " + join(users) + ")");
    }
  }
  const double big = 10;
  auto height = [&] { return r.number(*t, p, "height_m", active, 0, big, true, false, "m"); };
  auto width = [&](std::optional<double> h) -> std::optional<double> {
    if (!active && !t->contains("width_m") && !t->contains("height_width_ratio")) return std::nullopt;
    if (!r.exactly_one(*t, p, "width_m", "height_width_ratio")) return std::nullopt;
    if (t->contains("width_m")) return r.number(*t, p, "width_m", true, 0, big, true, false, "m");
    auto ratio = r.number(*t, p, "height_width_ratio", true, 0, 1000, true);
    if (ratio && h) return *h / *ratio;
    return std::nullopt;
  };
  using namespace geometry;
  if (L.profile == "rectangular") {
    auto h = height();
    auto w = width(h);
    L.shape = Rectangular{h.value_or(0), w.value_or(0)};
  } else if (L.profile == "triangular") {
    auto h = height();
    auto w = width(h);
    L.shape = Triangular{h.value_or(0), w.value_or(0)};
  } else if (L.profile == "ladder") {
    auto h = height();
    auto w = width(h);
    auto steps = r.integer(*t, p, "step_count", false, 1, 50).value_or(2);
    L.shape = Ladder{h.value_or(0), w.value_or(0), static_cast<int>(steps)};
  } else if (L.profile == "semicircle") {
    L.shape = Semicircle{height().value_or(0)};
  } else if (L.profile == "trapezoidal") {
    auto h = height();
    auto w = width(h);
    double top = 0;
    if (r.exactly_one(*t, p, "top_width_m", "face_angle_deg")) {
      if (t->contains("top_width_m")) {
        top = r.number(*t, p, "top_width_m", true, 0, big, false, false, "m").value_or(0);
      } else if (auto a = r.number(*t, p, "face_angle_deg", true, 0, 90, false, true, "deg"); a && h && w) {
        // face angle from the radial direction: each face leans inward by h tan(a)
        top = *w - 2 * *h * std::tan(core::deg_to_rad(*a));
      }
    }
    L.shape = Trapezoidal{h.value_or(0), w.value_or(0), top};
  } else if (L.profile == "tilted_roof") {
    // Total height and base height: height_m or tilted_height_m, and base_height_m or base_height_fraction
    // (of the total; default 0.5, seed 000 Figure 6's "4 + 4 mm" and "6 + 6 mm" designs).
    std::optional<double> total, base, tilted;
    if (t->contains("base_height_m") && t->contains("base_height_fraction"))
      r.problem(t->get("base_height_fraction"), p + "base_height_fraction", "give either base_height_m or base_height_fraction, not both");
    const auto fraction = r.number(*t, p, "base_height_fraction", false, 0, 1, true, true);
    if (t->contains("height_m") && t->contains("tilted_height_m"))
      r.problem(t->get("tilted_height_m"), p + "tilted_height_m", "give either height_m or tilted_height_m, not both");
    if (t->contains("tilted_height_m")) {
      tilted = r.number(*t, p, "tilted_height_m", true, 0, big, true, false, "m");
      base = r.number(*t, p, "base_height_m", active, 0, big, true, false, "m");
      if (tilted && base) total = *tilted + *base;
    } else {
      total = height();
      if (t->contains("base_height_m")) base = r.number(*t, p, "base_height_m", true, 0, big, true, false, "m");
      else if (total) base = *total * fraction.value_or(0.5);
      if (total && base) {
        if (*base >= *total)
          r.problem(t->get("base_height_m"), p + "base_height_m",
                    "must be below height_m (got " + fmt_double(*base) + " m; height_m = " + fmt_double(*total) + " m)");
        else
          tilted = *total - *base;
      }
    }
    auto w = width(total);
    L.shape = TiltedRoof{base.value_or(0), tilted.value_or(0), w.value_or(0)};
  }
}

void read_materials(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "materials", "", true);
  if (!t) return;
  for (auto&& [k, v] : *t) {
    const std::string name(k.str());
    const std::string p = "materials." + name + ".";
    if (!v.is_table()) {
      r.problem(&v, "materials." + name, "must be a table [materials." + name + "] (got " + type_name(v) + ")");
      continue;
    }
    const toml::table& m = *v.as_table();
    r.reject_unknown(m, p, kMaterialKeys);
    study::MaterialSpec mc;
    mc.name = name;
    mc.density_kg_m3 = r.number(m, p, "density_kg_m3", true, 0, 1e5, true, false, "kg/m3").value_or(0);
    mc.kn_N_m = r.number(m, p, "kn_N_m", false, 0, 1e15, true, false, "N/m");
    mc.ks_N_m = r.number(m, p, "ks_N_m", false, 0, 1e15, true, false, "N/m");
    mc.poisson_ratio = r.number(m, p, "poisson_ratio", false, -1, 0.5, true, true);
    if (m.contains("youngs_modulus_Pa") && m.contains("shear_modulus_Pa"))
      r.problem(m.get("shear_modulus_Pa"), p + "shear_modulus_Pa", "give either youngs_modulus_Pa or shear_modulus_Pa, not both");
    mc.youngs_modulus_Pa = r.number(m, p, "youngs_modulus_Pa", false, 0, 1e13, true, false, "Pa");
    mc.shear_modulus_Pa = r.number(m, p, "shear_modulus_Pa", false, 0, 1e13, true, false, "Pa");
    if (mc.shear_modulus_Pa && mc.poisson_ratio && !mc.youngs_modulus_Pa)
      mc.youngs_modulus_Pa = 2 * *mc.shear_modulus_Pa * (1 + *mc.poisson_ratio);
    if (mc.youngs_modulus_Pa && mc.poisson_ratio && !mc.shear_modulus_Pa)
      mc.shear_modulus_Pa = *mc.youngs_modulus_Pa / (2 * (1 + *mc.poisson_ratio));
    mc.restitution = r.number(m, p, "restitution", false, 0, 1, true, false).value_or(0.5);
    mc.friction = r.number(m, p, "friction", false, 0, 10).value_or(0.5);
    mc.rolling_friction = r.number(m, p, "rolling_friction", false, 0, 1).value_or(0.0);
    c.materials[name] = mc;
  }
}

void read_media(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::node* n = doc.get("media");
  if (!n) {
    r.problems.push_back(r.file() + ": [[media]]: missing: at least one size class of grinding media is required");
    return;
  }
  const toml::array* arr = n->as_array();
  if (!arr || arr->empty()) {
    r.problem(n, "media", "must be an array of tables [[media]] (got " + type_name(*n) + ")");
    return;
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node* e = arr->get(i);
    const std::string p = "media[" + std::to_string(i) + "].";
    if (!e->is_table()) {
      r.problem(e, "media[" + std::to_string(i) + "]", "must be a table (got " + type_name(*e) + ")");
      continue;
    }
    const toml::table& m = *e->as_table();
    r.reject_unknown(m, p, kMediaKeys);
    study::MediaSpec mc;
    mc.name = r.string(m, p, "name", false).value_or("media" + std::to_string(i));
    mc.diameter_m = r.number(m, p, "diameter_m", true, 0, 1, true, false, "m").value_or(0);
    if (r.exactly_one(m, p, "count", "fill_fraction")) {
      if (m.contains("count")) {
        // 0 leaves the class out (e.g. seed 000 Table 3's "big balls only" setups, --set media.small.count=0)
        if (auto k = r.integer(m, p, "count", true, 0, 5'000'000)) mc.count = static_cast<int>(*k);
      } else {
        mc.fill_fraction = r.number(m, p, "fill_fraction", true, 0, 0.6, true, false);
      }
    }
    mc.material = r.string(m, p, "material", true).value_or("");
    c.media.push_back(mc);
  }
}

void read_contact(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "contact", "", false);
  if (!t) return;
  const std::string p = "contact.";
  r.reject_unknown(*t, p, kContactKeys);
  c.contact.model = r.string(*t, p, "model", false, {"linear", "hertz_mindlin"}).value_or("hertz_mindlin");
  c.contact.rolling_friction = r.boolean(*t, p, "rolling_friction").value_or(true);
}

void read_run(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "run", "", false);
  if (!t) return;
  const std::string p = "run.";
  r.reject_unknown(*t, p, kRunKeys);
  study::RunSpec& R = c.run;
  R.spinup_revolutions = r.number(*t, p, "spinup_revolutions", false, 0, 1000).value_or(R.spinup_revolutions);
  R.measured_revolutions = r.number(*t, p, "measured_revolutions", false, 0, 10000, true).value_or(R.measured_revolutions);
  R.timestep_s = r.number(*t, p, "timestep_s", false, 0, 1e-2, true, false, "s");
  R.timestep_safety_factor = r.number(*t, p, "timestep_safety_factor", false, 0, 1, true).value_or(R.timestep_safety_factor);
  // TOML integers are signed 64-bit: a file reaches 0 .. 2^63-1 (a search sets the full 64-bit range directly)
  R.seed = static_cast<std::uint64_t>(
      r.integer(*t, p, "seed", false, 0, std::numeric_limits<long long>::max()).value_or(static_cast<long long>(R.seed)));
  R.threads = static_cast<int>(r.integer(*t, p, "threads", false, 0, 1024).value_or(R.threads));
  R.samples_per_revolution = static_cast<int>(r.integer(*t, p, "samples_per_revolution", false, 4, 100000).value_or(R.samples_per_revolution));
  R.overlap_limit_fraction = r.number(*t, p, "overlap_limit_fraction", false, 0, 1, true).value_or(R.overlap_limit_fraction);
  R.settle_max_s = r.number(*t, p, "settle_max_s", false, 0, 1000, true, false, "s").value_or(R.settle_max_s);
  R.max_particle_steps = r.number(*t, p, "max_particle_steps", false, 1e3, 1e15).value_or(R.max_particle_steps);
  R.energy_balance_tolerance = r.number(*t, p, "energy_balance_tolerance", false, 0, 1, true).value_or(R.energy_balance_tolerance);
  R.allow_energy_mismatch = r.boolean(*t, p, "allow_energy_mismatch").value_or(R.allow_energy_mismatch);
  if (R.timestep_safety_factor > 0.35)
    r.warning(t->get("timestep_safety_factor"), p + "timestep_safety_factor",
              "above 0.35 of the critical time step; results may depend on the step (got " + fmt_double(R.timestep_safety_factor) + ")");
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

/// Every key a design variable may name, as --set takes it: the fixed tables' keys, and those of each material
/// and media class the config defines (media by name and by index).
std::vector<std::string> design_keys(const study::MillSpec& c) {
  std::vector<std::string> keys;
  for (const auto& k : kMillKeys) keys.push_back("mill." + k);
  for (const auto& k : all_lifter_keys()) keys.push_back("lifters." + k);
  for (const auto& [name, _] : c.materials)
    for (const auto& k : kMaterialKeys) keys.push_back("materials." + name + "." + k);
  for (std::size_t i = 0; i < c.media.size(); ++i)
    for (const auto& k : kMediaKeys) {
      if (k == "name") continue;
      keys.push_back("media." + c.media[i].name + "." + k);
      keys.push_back("media." + std::to_string(i) + "." + k);
    }
  for (const auto& k : kContactKeys) keys.push_back("contact." + k);
  for (const auto& k : kRunKeys) keys.push_back("run." + k);
  return keys;
}

/// Checks that a design variable names a real key: a misspelt one would make every design fail to load, or
/// (for a table the reader does not check) be silently ignored, only once the search runs.
bool check_design_key(Reader& r, const toml::node& v, const std::string& vkey, const std::string& key, const study::MillSpec& c) {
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
    what += same.empty() ? " (allowed: keys of [mill], [lifters], [materials.NAME], [[media]] as media.NAME.key, [contact], [run])"
                         : " (allowed: " + join(same) + ")";
  }
  r.problem(&v, vkey, what);
  return false;
}

void read_search(Reader& r, const toml::table& doc, study::MillSpec& c) {
  const toml::table* t = r.table(doc, "search", "", false);
  if (!t) return;
  const std::string p = "search.";
  study::SearchSpec& S = c.search;
  S.initial_designs = static_cast<int>(r.integer(*t, p, "initial_designs", false, 1, 10000).value_or(S.initial_designs));
  S.batch = static_cast<int>(r.integer(*t, p, "batch", false, 1, 256).value_or(S.batch));
  S.budget = static_cast<int>(r.integer(*t, p, "budget", false, 1, 100000).value_or(S.budget));
  std::vector<std::string> objective_names;
  for (const auto& [n, _] : known_objectives()) objective_names.push_back(n);
  for (auto&& [k, v] : *t) {
    const std::string key(k.str());
    if (key == "initial_designs" || key == "batch" || key == "budget") continue;
    if (key == "reference_point") {
      const toml::array* arr = v.as_array();
      bool good = arr && !arr->empty();
      if (arr)
        for (const toml::node& e : *arr) good = good && e.is_number() && std::isfinite(e.value<double>().value());
      if (!good) {
        r.problem(&v, p + key, "must be a non-empty array of finite numbers, one per objective in its own unit (got " + show(v) + ")");
        continue;
      }
      for (const toml::node& e : *arr) S.reference_point.push_back(e.value<double>().value());
      continue;
    }
    if (key == "objectives") {
      const toml::array* arr = v.as_array();
      if (!arr || arr->empty()) {
        r.problem(&v, p + key, "must be a non-empty array of \"name:min\" or \"name:max\" strings");
        continue;
      }
      for (const toml::node& e : *arr) {
        auto s = e.value<std::string>();
        const auto colon = s ? s->find(':') : std::string::npos;
        const std::string name = s ? s->substr(0, colon) : "";
        const std::string dir = (s && colon != std::string::npos) ? s->substr(colon + 1) : "";
        if (!s || std::find(objective_names.begin(), objective_names.end(), name) == objective_names.end() ||
            (dir != "min" && dir != "max")) {
          r.problem(&e, p + key, "bad objective (got " + show(e) + "; allowed NAME:min or NAME:max with NAME one of " +
                                     join(objective_names) + ")");
          continue;
        }
        S.objectives.push_back({name, dir == "max"});
      }
      continue;
    }
    // A design variable: "section.key" = { min, max } (integer bounds make it an integer) or [choices].
    const std::string vkey = p + "\"" + key + "\"";
    if (key.find('.') == std::string::npos) {
      r.problem(&v, p + key, "unknown key (known: objectives, reference_point, initial_designs, batch, budget, or a quoted design key "
                             "such as \"lifters.height_m\")");
      continue;
    }
    if (!check_design_key(r, v, vkey, key, c)) continue;
    study::SearchVariable var;
    var.key = key;
    if (const toml::table* range = v.as_table()) {
      r.reject_unknown(*range, vkey + ".", {"min", "max"});
      const toml::node* lo = range->get("min");
      const toml::node* hi = range->get("max");
      if (!lo || !hi || !lo->is_number() || !hi->is_number()) {
        r.problem(&v, vkey, "a range needs numeric min and max, e.g. { min = 4, max = 12 }");
        continue;
      }
      var.kind = (lo->is_integer() && hi->is_integer()) ? study::SearchVariable::Kind::integer : study::SearchVariable::Kind::continuous;
      const std::optional<double> lo_x = as_double(*lo), hi_x = as_double(*hi);
      if (!lo_x || !hi_x) {
        r.problem(lo_x ? hi : lo, vkey + (lo_x ? ".max" : ".min"), inexact_integer_message(lo_x ? *hi : *lo));
        continue;
      }
      if (!std::isfinite(*lo_x) || !std::isfinite(*hi_x)) {
        r.problem(&v, vkey, "a range needs finite min and max (got min = " + literal(*lo) + ", max = " + literal(*hi) + ")");
        continue;
      }
      var.min = *lo_x;
      var.max = *hi_x;
      if (!(var.min < var.max)) {
        r.problem(&v, vkey, "min must be below max (got min = " + fmt_double(var.min) + ", max = " + fmt_double(var.max) + ")");
        continue;
      }
    } else if (const toml::array* choices = v.as_array()) {
      var.kind = study::SearchVariable::Kind::categorical;
      for (const toml::node& e : *choices) var.choices.push_back(literal(e));
      if (var.choices.size() < 2) {
        r.problem(&v, vkey, "a list of choices needs at least two entries");
        continue;
      }
    } else {
      r.problem(&v, vkey, "must be a range { min = ..., max = ... } or a list of choices (got " + type_name(v) + ")");
      continue;
    }
    S.variables.push_back(var);
  }
}

void cross_check(Reader& r, study::MillSpec& c) {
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
  if (c.lifters.count > 0 && need_material("lifters.material", c.lifters.material)) used.insert(c.lifters.material);
  for (std::size_t i = 0; i < c.media.size(); ++i)
    if (need_material("media[" + std::to_string(i) + "].material", c.media[i].material)) used.insert(c.media[i].material);

  // Each used material must carry the parameters of the chosen contact model.
  for (const auto& name : used) {
    const study::MaterialSpec& m = c.materials.at(name);
    const std::string p = "materials." + name + ".";
    if (c.contact.model == "linear") {
      if (!m.kn_N_m) r.problems.push_back(r.file() + ": " + p + "kn_N_m: missing (required by contact.model = \"linear\")");
      if (!m.ks_N_m) r.problems.push_back(r.file() + ": " + p + "ks_N_m: missing (required by contact.model = \"linear\")");
    } else {
      if (!m.youngs_modulus_Pa) r.problems.push_back(r.file() + ": " + p + "youngs_modulus_Pa: missing (or shear_modulus_Pa; required by contact.model = \"hertz_mindlin\")");
      if (!m.poisson_ratio) r.problems.push_back(r.file() + ": " + p + "poisson_ratio: missing (required by contact.model = \"hertz_mindlin\")");
    }
  }

  if (!c.media.empty() && std::all_of(c.media.begin(), c.media.end(), [](const study::MediaSpec& m) { return m.count && *m.count == 0; }))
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
  if (c.lifters.count > 0 && std::isfinite(c.lifters.helical_pitch_m) && d > 0 && c.mill.diameter_m > 0) {
    const double floor_m = 2 * core::pi * std::sqrt(c.mill.diameter_m / 2 * d);
    if (!(std::abs(c.lifters.helical_pitch_m) > floor_m))
      r.problem(nullptr, "lifters.helical_pitch_m",
                "[helical_pitch_too_short] |pitch| = " + fmt_double(std::abs(c.lifters.helical_pitch_m)) +
                    " m twists too fast for the wall query (allowed: |pitch| > 2 pi sqrt(R d) = " + fmt_double(floor_m) +
                    " m for R = " + fmt_double(c.mill.diameter_m / 2) + " m and the largest ball d = " + fmt_double(d) +
                    " m; omit the key or give inf for straight lifters)");
  }
  if (c.lifters.count > 0) {
    for (const auto& problem : geometry::profile_problems(c.lifters.shape))
      r.problems.push_back(r.file() + ": lifters: " + problem);
  }
}

}  // namespace

std::vector<std::string> profiles_using_key(const std::string& key) {
  const std::string k = key.rfind("lifters.", 0) == 0 ? key.substr(8) : key;
  if (k == key || std::find(kLifterCommon.begin(), kLifterCommon.end(), k) != kLifterCommon.end()) return {};
  std::vector<std::string> users;
  for (const auto& [name, ks] : kProfileKeys)
    if (std::find(ks.begin(), ks.end(), k) != ks.end()) users.push_back(name);
  if (users.size() == kProfileKeys.size()) return {};
  return users;
}

const std::vector<std::pair<std::string, std::string>>& known_objectives() {
  static const std::vector<std::pair<std::string, std::string>> k = {
      {"net_power", "W"}, {"kinetic_energy", "J"}, {"milling_rate", "J/contact"},
      {"cataracting_fraction", "-"}, {"impact_energy_rate", "W"}};
  return k;
}

study::MillSpec load_config(const std::string& path, const std::vector<std::string>& overrides) {
  // The path goes into every message, the JSON and the archive, which hold UTF-8 only: refuse it here rather
  // than after the DEM has run.
  if (const std::size_t bad = core::invalid_utf8_at(path); bad != std::string::npos)
    throw core::InputError(core::printable(path) + ": the config file name has byte " + core::printable(path.substr(bad, 1)) +
                           " at position " + std::to_string(bad + 1) +
                           ", which is not UTF-8 (allowed: a UTF-8 file name; rename or link the file)");
  if (!std::filesystem::exists(path)) throw core::InputError(path + ": no such file");
  if (std::filesystem::is_directory(path)) throw core::InputError(path + ": is a directory, not a config file");
  toml::table doc;
  try {
    doc = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw core::InputError(path + ":" + std::to_string(e.source().begin.line) + ":" +
                           std::to_string(e.source().begin.column) + ": malformed TOML: " + std::string(e.description()));
  }
  std::map<std::string, std::string> origin;
  for (const auto& o : overrides) {
    const std::string key = apply_override(doc, o);
    origin[key] = o;
  }
  // The mill speed has two forms; a --set of one replaces the other given in the file (both by --set is still
  // refused as "not both").
  for (const auto& [given, other] : {std::pair<std::string, std::string>{"speed_rpm", "speed_fraction_critical"},
                                     {"speed_fraction_critical", "speed_rpm"}})
    if (origin.count("mill." + given) && !origin.count("mill." + other))
      if (toml::table* mill = doc.get_as<toml::table>("mill")) mill->erase(other);
  Reader r(path, origin);
  r.reject_unknown(doc, "", {"mill", "lifters", "media", "materials", "contact", "run", "search"});
  study::MillSpec c;
  c.path = path;
  read_materials(r, doc, c);
  read_mill(r, doc, c);
  read_lifters(r, doc, c);
  read_media(r, doc, c);
  read_contact(r, doc, c);
  read_run(r, doc, c);
  read_search(r, doc, c);
  if (r.problems.empty()) cross_check(r, c);
  if (!r.problems.empty()) throw core::InputError(r.problems);
  c.warnings = r.warnings;
  return c;
}

}  // namespace liftopt::app
