#include "study/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "study/calibration/detail.hpp"

namespace liftopt::study {
namespace calibration_detail {

std::vector<double> coordinates_of(const std::vector<FitParameter>& ps, const std::vector<double>& values) {
  std::vector<double> c;
  for (std::size_t i = 0; i < ps.size(); ++i) c.push_back(ps[i].coordinate(values[i]));
  return c;
}

std::vector<double> values_of(const std::vector<FitParameter>& ps, const std::vector<double>& coordinates) {
  std::vector<double> v;
  for (std::size_t i = 0; i < ps.size(); ++i) v.push_back(ps[i].value(coordinates[i]));
  return v;
}

}  // namespace calibration_detail

using calibration_detail::parse_double;
using calibration_detail::trim;

namespace {

/// Fields of a material that a calibration may fit, with their default search range. Stiffnesses and moduli
/// default to a decade either side of the config's value (on a log scale); the rest to physical ranges.
struct FittableField {
  const char* field;
  bool log_scale;
  double lower, upper;      ///< absolute bounds, or factors of the base value when relative
  bool relative;
};
constexpr FittableField fittable_fields[] = {
    {"friction", false, 0.05, 1.0, false},
    {"restitution", false, 0.1, 0.95, false},
    {"rolling_friction", false, 0.0, 0.1, false},
    {"poisson_ratio", false, 0.1, 0.45, false},
    {"kn_N_m", true, 0.1, 10.0, true},
    {"ks_N_m", true, 0.1, 10.0, true},
    {"youngs_modulus_Pa", true, 0.1, 10.0, true},
    {"shear_modulus_Pa", true, 0.1, 10.0, true},
    {"density_kg_m3", false, 0.5, 2.0, true},
};

std::string fittable_list() {
  std::string s;
  for (const auto& f : fittable_fields) s += (s.empty() ? "" : ", ") + std::string(f.field);
  return s;
}

/// The config's value of materials.NAME.FIELD (NaN when the field is unset).
double material_value(const MaterialSpec& m, const std::string& field) {
  const auto opt_or_nan = [](const std::optional<double>& v) { return v ? *v : std::numeric_limits<double>::quiet_NaN(); };
  if (field == "friction") return m.friction;
  if (field == "restitution") return m.restitution;
  if (field == "rolling_friction") return m.rolling_friction;
  if (field == "poisson_ratio") return opt_or_nan(m.poisson_ratio);
  if (field == "kn_N_m") return opt_or_nan(m.kn_N_m);
  if (field == "ks_N_m") return opt_or_nan(m.ks_N_m);
  if (field == "youngs_modulus_Pa") return opt_or_nan(m.youngs_modulus_Pa);
  if (field == "shear_modulus_Pa") return opt_or_nan(m.shear_modulus_Pa);
  if (field == "density_kg_m3") return m.density_kg_m3;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::string FitParameter::name() const {
  std::string s;
  for (const auto& k : keys) s += (s.empty() ? "" : "+") + k;
  return s;
}

std::vector<FitParameter> parse_fit_parameters(const std::vector<std::string>& items, const MillSpec& base) {
  const std::string& base_config_path = base.path;
  std::vector<std::string> problems;
  std::vector<FitParameter> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    FitParameter p;
    std::stringstream keys(item.substr(0, eq));
    for (std::string k; std::getline(keys, k, '+');) p.keys.push_back(trim(k));
    bool bounds_given = false;
    if (eq != std::string::npos) {
      const std::string range = item.substr(eq + 1);
      const auto colon = range.find(':');
      if (colon == std::string::npos || !parse_double(range.substr(0, colon), p.lower) || !parse_double(range.substr(colon + 1), p.upper) ||
          !(p.lower < p.upper)) {
        problems.push_back("--fit " + item + ": bounds must be LO:HI with LO < HI, e.g. --fit materials.glass.friction=0.1:0.6");
        continue;
      }
      bounds_given = true;
    }
    const FittableField* field = nullptr;
    double base_value = std::numeric_limits<double>::quiet_NaN();
    bool ok = true;
    for (const std::string& key : p.keys) {
      const auto first = key.find('.'), last = key.rfind('.');
      const std::string name = first != last ? key.substr(first + 1, last - first - 1) : "";
      const std::string fname = last != std::string::npos ? key.substr(last + 1) : "";
      const FittableField* f = nullptr;
      for (const auto& c : fittable_fields)
        if (fname == c.field) f = &c;
      if (key.rfind("materials.", 0) != 0 || first == last || !f) {
        problems.push_back("--fit " + item + ": '" + key + "' is not a material parameter; expected materials.NAME.FIELD with FIELD one of " + fittable_list());
        ok = false;
        continue;
      }
      const auto m = base.materials.find(name);
      if (m == base.materials.end()) {
        std::string known;
        for (const auto& [n, _] : base.materials) known += (known.empty() ? "" : ", ") + n;
        problems.push_back("--fit " + item + ": " + base_config_path + " has no material '" + name + "' (it has " + known + ")");
        ok = false;
        continue;
      }
      const bool linear = base.contact.model == "linear";
      const bool linear_only = fname == "kn_N_m" || fname == "ks_N_m";
      const bool hertz_only = fname == "youngs_modulus_Pa" || fname == "shear_modulus_Pa" || fname == "poisson_ratio";
      if ((linear && hertz_only) || (!linear && linear_only)) {
        problems.push_back("--fit " + item + ": " + key + " is not used by contact.model = \"" + base.contact.model +
                           "\"; fit " + (linear ? "kn_N_m or ks_N_m" : "youngs_modulus_Pa") + " instead");
        ok = false;
      }
      if (fname == "rolling_friction" && !base.contact.rolling_friction) {
        problems.push_back("--fit " + item + ": rolling friction is off (contact.rolling_friction = false), so " + key + " has no effect");
        ok = false;
      }
      if (field && field != f) {
        problems.push_back("--fit " + item + ": keys tied with '+' must be the same kind of parameter");
        ok = false;
      }
      field = f;
      if (!std::isfinite(base_value)) base_value = material_value(m->second, fname);
    }
    if (!ok) continue;
    p.log_scale = field->log_scale;
    if (!bounds_given) {
      if (field->relative) {
        if (!(std::isfinite(base_value) && base_value > 0)) {
          problems.push_back("--fit " + item + ": the config sets no value to range around; give bounds, e.g. " + p.name() + "=LO:HI");
          continue;
        }
        p.lower = base_value * field->lower;
        p.upper = base_value * field->upper;
      } else {
        p.lower = field->lower;
        p.upper = field->upper;
      }
    }
    if (p.log_scale && p.lower <= 0) {
      problems.push_back("--fit " + item + ": " + p.name() + " is searched on a log scale; its lower bound must be > 0");
      continue;
    }
    for (const auto& q : out)
      for (const auto& k : q.keys)
        if (std::find(p.keys.begin(), p.keys.end(), k) != p.keys.end()) problems.push_back("--fit " + item + ": " + k + " is fitted twice");
    out.push_back(p);
  }
  if (!problems.empty()) throw core::InputError(problems);
  return out;
}

}  // namespace liftopt::study
