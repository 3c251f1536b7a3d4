#include "study/identity.hpp"
#include "study/ore.hpp"

#include <cmath>
#include <variant>

namespace liftopt::study {
namespace {

using nlohmann::json;

json number(double x) { return std::isfinite(x) ? json(x) : json(x > 0 ? "infinity" : x < 0 ? "-infinity" : "nan"); }

template <class T>
json optional(const std::optional<T>& x) {
  if (!x) return nullptr;
  if constexpr (std::is_floating_point_v<T>) return number(*x);
  else return json(*x);
}

json shape_json(const geometry::LifterProfile& shape) {
  json j{{"profile", std::string(geometry::profile_name(shape))}};
  for (const geometry::ProfileDimension& d : geometry::profile_dimensions(shape))
    j[std::string(d.key)] = d.is_count ? json(static_cast<int>(d.value)) : number(d.value);
  return j;
}

const char* kind_name(SearchVariable::Kind k) {
  switch (k) {
    case SearchVariable::Kind::continuous: return "continuous";
    case SearchVariable::Kind::integer: return "integer";
    case SearchVariable::Kind::categorical: return "categorical";
  }
  return "continuous";
}

// "a/b/c" JSON pointer to "a.b.c" (a '/' in a key, an interaction row's "steel/liner", comes escaped as ~1 and
// stays a '/'; a '.' in a key, such as a search variable's "lifters.height_m", stays as it is, so the flattened key
// reads like the --set key it comes from).
std::string dotted(const std::string& pointer) {
  std::string s;
  for (std::size_t i = 1; i <= pointer.size(); ++i) {
    if (i == pointer.size()) break;
    const char ch = pointer[i];
    s += ch == '/' ? '.' : ch;
  }
  // JSON pointer escapes: ~1 is '/', ~0 is '~'
  for (std::size_t p; (p = s.find("~1")) != std::string::npos;) s.replace(p, 2, "/");
  for (std::size_t p; (p = s.find("~0")) != std::string::npos;) s.replace(p, 2, "~");
  return s;
}

}  // namespace

json resolved_config_json(const MillSpec& c) {
  json j;
  const auto& M = c.mill;
  j["mill"] = {{"diameter_m", number(M.diameter_m)},
               {"length_m", number(M.length_m)},
               {"speed_rpm", number(M.speed_rpm)},
               {"speed_fraction_critical", number(M.speed_fraction_critical)},
               {"periodic_axial", M.periodic_axial},
               {"shell_material", M.shell_material},
               {"lid_material", M.lid_material}};
  if (M.belly_length_m > 0) j["mill"]["belly_length_m"] = number(M.belly_length_m);  // listed only when given
  auto row_json = [](const LiftersSpec& L) {
    return json{{"count", L.count},
                {"profile", L.profile},
                {"shape", shape_json(L.shape)},
                {"helical_pitch_m", number(L.helical_pitch_m)},
                {"first_lifter_angle_rad", number(L.first_lifter_angle_rad)},
                {"material", L.material},
                {"max_height_fraction_of_radius", number(L.max_height_fraction_of_radius)}};
  };
  if (!c.lifter_rows_given) {
    j["lifters"] = row_json(c.lifter_rows.front());  // the single [lifters] table, as it always was
  } else {
    // [[lifters]] rows by name (config.lifters.high.count), each with its place in the numbering of the lifters
    json rows = json::object();
    for (std::size_t i = 0; i < c.lifter_rows.size(); ++i) {
      json r = row_json(c.lifter_rows[i]);
      r["row"] = i;
      rows[c.lifter_rows[i].name] = r;
    }
    j["lifters"] = rows;
  }
  json media = json::object();
  for (const auto& m : c.media) {
    media[m.name] = {{"diameter_m", number(m.diameter_m)},
                     {"count", optional(m.count)},
                     {"fill_fraction", optional(m.fill_fraction)},
                     {"material", m.material}};
    // the charge's newer keys only where given, so that a class given as before keeps its identity
    if (m.is_ore()) media[m.name]["kind"] = m.kind;
    if (!m.size_distribution_mm.empty()) {
      json sizes = json::array();
      for (const auto& [d_mm, f] : m.size_distribution_mm) sizes.push_back({number(d_mm), number(f)});
      media[m.name]["size_distribution_mm"] = sizes;
    }
    if (m.mass_kg) media[m.name]["mass_kg"] = number(*m.mass_kg);
    if (m.ball_filling_fraction) media[m.name]["ball_filling_fraction"] = number(*m.ball_filling_fraction);
    if (m.interstitial_filling) media[m.name]["interstitial_filling"] = number(*m.interstitial_filling);
  }
  j["media"] = media;
  json materials = json::object();
  for (const auto& [name, m] : c.materials)
    materials[name] = {{"density_kg_m3", number(m.density_kg_m3)},
                       {"kn_N_m", optional(m.kn_N_m)},
                       {"ks_N_m", optional(m.ks_N_m)},
                       {"youngs_modulus_Pa", optional(m.youngs_modulus_Pa)},
                       {"shear_modulus_Pa", optional(m.shear_modulus_Pa)},
                       {"poisson_ratio", optional(m.poisson_ratio)},
                       {"restitution", number(m.restitution)},
                       {"friction", number(m.friction)},
                       {"rolling_friction", number(m.rolling_friction)}};
  j["materials"] = materials;
  // only when the table has rows, so that the identity of a config without one is what it was before the table
  if (!c.interactions.empty()) {
    json rows = json::object();
    for (const InteractionSpec& row : c.interactions)
      rows[row.pair_name()] = {{"friction", optional(row.friction)},
                               {"restitution", optional(row.restitution)},
                               {"rolling_friction", optional(row.rolling_friction)},
                               {"kn_N_m", optional(row.kn_N_m)},
                               {"ks_N_m", optional(row.ks_N_m)}};
    j["interactions"] = rows;
  }
  j["contact"] = {{"model", c.contact.model}, {"rolling_friction", c.contact.rolling_friction}};
  const auto& R = c.run;
  j["run"] = {{"spinup_revolutions", number(R.settings.spinup_revolutions)},
              {"measured_revolutions", number(R.settings.measured_revolutions)},
              {"timestep_s", R.settings.timestep_s > 0 ? json(R.settings.timestep_s) : json(nullptr)},  // null: automatic
              {"timestep_safety_factor", number(R.settings.timestep_fraction)},
              {"seed", R.seed},
              {"threads", R.settings.threads},
              {"samples_per_revolution", R.settings.samples_per_revolution},
              {"overlap_limit_fraction", number(R.settings.overlap_limit_fraction)},
              {"settle_max_s", number(R.settings.settle_max_s)},
              {"settle_kinetic_energy_fraction", number(R.settings.settle_kinetic_energy_fraction)},
              {"max_particle_steps", number(R.max_particle_steps)},
              {"energy_balance_tolerance", number(R.energy_balance_tolerance)},
              {"allow_energy_mismatch", R.allow_energy_mismatch}};
  // adaptive run length only where asked for (a fixed-length run's entry stays as it was, though a new build
  // changes the identity anyway through liftopt.commit); a different target (or none) is a different evaluation
  if (R.target_relative_stderr > 0) j["run"]["target_relative_stderr"] = number(R.target_relative_stderr);
  // the ore decides the grinding objectives; a config without [ore] has no grinding and no "ore" entry
  if (c.ore_given) j["ore"] = ore_json(c.ore);
  const auto& S = c.search;
  json vars = json::object();
  for (const auto& v : S.variables) {
    json x{{"kind", kind_name(v.kind)}};
    if (v.kind == SearchVariable::Kind::categorical) x["choices"] = v.choices;
    else {
      x["min"] = number(v.min);
      x["max"] = number(v.max);
    }
    vars[v.key] = x;
  }
  json objectives = json::array();
  for (const auto& o : S.objectives) objectives.push_back(o.name + (o.maximize ? ":max" : ":min"));
  json reference = json::array();
  for (double x : S.reference_point) reference.push_back(number(x));
  j["search"] = {{"variables", vars},
                 {"objectives", objectives},
                 {"reference_point", reference},
                 {"initial_designs", S.initial_designs},
                 {"batch", S.batch},
                 {"budget", S.budget}};
  if (S.target_relative_stderr > 0) j["search"]["target_relative_stderr"] = number(S.target_relative_stderr);
  if (!S.objective_target_relative_stderr.empty()) {
    json t = json::object();
    for (const auto& [name, x] : S.objective_target_relative_stderr) t[name] = number(x);
    j["search"]["objective_target_relative_stderr"] = t;
  }
  return j;
}

std::map<std::string, std::string> evaluation_identity(const MillSpec& c) {
  json j = resolved_config_json(c);
  for (const char* k : {"budget", "batch", "initial_designs"}) j["search"].erase(k);
  j["run"].erase("max_particle_steps");  // refuses a run before it starts; changes no stored result
  j["mill"].erase("belly_length_m");       // scales a printed figure; changes no stored result
  std::map<std::string, std::string> out;
  // an empty object or array (no reference point) flattens to one null entry, so it is compared too
  const json flat = j.flatten();
  for (const auto& [pointer, value] : flat.items()) out["config." + dotted(pointer)] = value.dump();
  return out;
}

}  // namespace liftopt::study
