#include "study/ore.hpp"

#include <cmath>
#include <map>

#include "core/units.hpp"
#include "study/charge.hpp"

namespace liftopt::study {

objectives::grinding::CaptureSetup capture_setup(const MillSpec& config) {
  objectives::grinding::CaptureSetup s;
  double balls = 0, radius_sum = 0, ball_volume = 0, ore_mass = 0;
  for (const ChargeSize& z : resolve_charge(config)) {
    if (z.ore) {
      ore_mass += z.mass_kg;
      continue;
    }
    balls += z.count;
    radius_sum += z.count * z.diameter_m / 2;
    const auto m = config.materials.find(z.material);
    if (m != config.materials.end() && m->second.density_kg_m3 > 0) ball_volume += z.mass_kg / m->second.density_kg_m3;
  }
  s.ball_radius_m = balls > 0 ? radius_sum / balls : 0;
  s.ore_mass_kg = ore_mass > 0 ? ore_mass : 0.4 * config.ore.interstitial_filling * ball_volume * config.ore.density_kg_m3;
  // the scene's materials in its order (study/mill_case.cpp numbers them as the map iterates), each with the role
  // and number-mean radius of the media made of it; a material of both balls and ore is refused by read_spec
  // when there is an [ore] table
  using Role = objectives::grinding::CaptureMaterial::Role;
  std::map<std::string, std::pair<double, double>> count_and_radius_sum;
  std::map<std::string, bool> ore_material;
  for (const ChargeSize& z : resolve_charge(config)) {
    auto& [n, sum] = count_and_radius_sum[z.material];
    n += z.count, sum += z.count * z.diameter_m / 2;
    ore_material[z.material] = ore_material[z.material] || z.ore;
  }
  for (const auto& [name, m] : config.materials) {
    objectives::grinding::CaptureMaterial cm;
    cm.name = name;
    if (const auto it = count_and_radius_sum.find(name); it != count_and_radius_sum.end()) {
      cm.role = ore_material[name] ? Role::ore : Role::balls;
      cm.radius_m = it->second.first > 0 ? it->second.second / it->second.first : 0;
    }
    s.materials.push_back(cm);
  }
  return s;
}

void add_grinding(objectives::MillObjectives& o, const MillSpec& config, const dem::RunRecord& run) {
  // Only a config that names its ore grinds one: the default ore is a stated typical one, not the user's, and
  // figures for an ore nobody gave would read as a prediction.
  if (!config.ore_given) return;
  const objectives::grinding::CaptureSetup s = capture_setup(config);
  if (!(s.ball_radius_m > 0) || !(s.ore_mass_kg > 0)) return;
  o.grinding = objectives::grinding::grinding_figures(config.ore, s, run);
  o.grinding_rate_t_h = o.grinding->grinding_rate_t_h;
  o.specific_energy_kWh_t = o.grinding->specific_energy_kWh_t;
}

}  // namespace liftopt::study

#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace liftopt::study {
namespace {

std::string est(const dem::Estimate& e, int digits = 3) { return core::format_estimate(e.mean, e.stderr_, digits); }
std::string num(double x, int digits = 3) { return core::format_number(x, digits); }

nlohmann::json histogram_json(const dem::EnergyHistogram& h) {
  nlohmann::json j = nlohmann::json::object();
  for (int q = 0; q < dem::pair_kind_count; ++q)
    if (!h.counts[static_cast<std::size_t>(q)].empty()) j[std::string(dem::pair_kind_names[static_cast<std::size_t>(q)])] = h.counts[static_cast<std::size_t>(q)];
  return j;
}

/// The joint split by kind and material pair: per kind the pairs with collisions, {"a", "b", "counts"} (the
/// indices of grinding.capture_materials; a wall contact's a is the particle's material).
nlohmann::json joint_split_json(const dem::EnergyHistogram& h) {
  nlohmann::json j = nlohmann::json::object();
  const int nm = h.material_count;
  for (int q = 0; q < dem::pair_kind_count; ++q) {
    const auto& pairs = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)];
    nlohmann::json list = nlohmann::json::array();
    for (int a = 0; a < nm; ++a)
      for (int b = 0; b < nm; ++b) {
        const std::size_t p = static_cast<std::size_t>(a * nm + b);
        if (p < pairs.size() && !pairs[p].empty()) list.push_back({{"a", a}, {"b", b}, {"counts", pairs[p]}});
      }
    if (!list.empty()) j[std::string(dem::pair_kind_names[static_cast<std::size_t>(q)])] = list;
  }
  return j;
}

const char* role_name(objectives::grinding::CaptureMaterial::Role r) {
  using Role = objectives::grinding::CaptureMaterial::Role;
  return r == Role::ore ? "ore" : r == Role::balls ? "balls" : "wall";
}

}  // namespace

nlohmann::json ore_json(const objectives::grinding::Ore& o) {
  namespace gr = objectives::grinding;
  nlohmann::json j = {{"A_percent", o.A_percent},
          {"b_t_kWh", o.b_t_kWh},
          {"density_kg_m3", o.density_kg_m3},
          {"top_size_m", o.top_size_m},
          {"size_classes", o.classes},
          {"feed_form", o.feed.form == gr::Feed::Form::rosin_rammler ? "rosin_rammler" : "gaudin_schuhmann"},
          {"feed_F80_m", o.feed.F80_m},
          {"feed_modulus", o.feed.modulus},
          {"breakage_function", o.appearance.family == gr::Appearance::Family::austin ? "austin" : "t10_rosin_rammler"},
          {"breakage_beta", o.appearance.beta},
          {"breakage_phi", o.appearance.phi},
          {"breakage_gamma", o.appearance.gamma},
          {"target_P80_m", o.target_P80_m},
          {"product_size_m", o.product_size_m},
          {"interstitial_filling", o.interstitial_filling},
          {"monolayer_packing", o.monolayer_packing},
          {"max_grind_time_s", o.max_time_s}};
  // likewise the t10 breakage probability: only the fracture-energy model adds its keys
  if (o.breakage_probability == gr::Ore::BreakageProbability::fracture_energy) {
    j["breakage_probability"] = "fracture_energy";
    j["fracture_e_inf_J_kg"] = o.fracture.e_inf_J_kg;
    j["fracture_d0_m"] = o.fracture.d0_m;
    j["fracture_phi"] = o.fracture.phi;
    j["fracture_sigma"] = o.fracture.sigma;
    j["fracture_max_ratio"] = o.fracture.max_ratio;
    j["fracture_b_prime"] = o.fracture.b_prime;
  }
  // a batch grind's settings keep the keys they always had, so that the identity of a stored batch search is unchanged
  if (o.grind == gr::Ore::Grind::continuous) {
    j["grind"] = "continuous";
    j["feed_rate_t_h"] = o.feed_rate_t_h;
  }
  return j;
}

std::string grinding_report(const objectives::grinding::GrindingFigures& g, const double dem_wall_s) {
  namespace gr = objectives::grinding;
  const gr::Ore& o = g.ore;
  const gr::GrindResult& w = g.window;
  std::ostringstream os;
  const bool continuous = w.continuous;
  // a continuous mill's "time" is the mean residence time: ore hold-up / feed rate
  const std::string time_name = continuous ? "residence time" : "time";
  os << "grinding (" << (continuous ? "continuous, perfectly mixed mill" : "batch grind")
     << ", breakage rates from the collision spectra; objectives/grinding):\n";
  const bool fracture = o.breakage_probability == gr::Ore::BreakageProbability::fracture_energy;  // no JK b then
  os << "  ore                          A = " << num(o.A_percent) << " %, " << (fracture ? "" : "b = " + num(o.b_t_kWh) + " t/kWh, ")
     << num(o.density_kg_m3, 4) << " kg/m^3, feed F80 " << num(o.feed.F80_m * 1e3) << " mm, "
     << (o.appearance.family == gr::Appearance::Family::austin ? "Austin B" : "t10 Rosin-Rammler progeny") << "\n";
  if (fracture)
    os << "  fracture energy (UFRJ)       e50 = " << num(o.fracture.e_inf_J_kg) << " J/kg x (1 + (" << num(o.fracture.d0_m * 1e3)
       << " mm / d)^" << num(o.fracture.phi) << "), sigma " << num(o.fracture.sigma) << ", e_max " << num(o.fracture.max_ratio)
       << " x e50, t10 = A (1 - exp(-" << num(o.fracture.b_prime) << " e / e50)); no damage accumulation\n";
  os << "  ore hold-up                  " << num(g.setup.ore_mass_kg) << " kg (balls' mean diameter " << num(g.setup.ball_radius_m * 2e3)
     << " mm)\n";
  // with ore media the collisions are told apart by material pair (objectives/grinding/breakage_rates.hpp)
  if (g.collisions.by_material_pair)
    os << "  collisions nipping ore       " << num(g.collisions.ball_nips_per_s, 4) << " /s ball-ball and ball-wall, "
       << num(g.collisions.ball_ore_per_s, 4) << " /s ball on ore (R_eff = R_b R_o / (R_b + R_o)); " << num(g.collisions.skipped_per_s, 4)
       << " /s ore-ore and ore-wall nip none\n";
  // labels padded to the column of the lines above, whatever the sizes' digits
  const auto label = [](std::string text) { return "  " + text.append(text.size() < 29 ? 29 - text.size() : 1, ' '); };
  os << label(time_name + " to P80 = " + num(o.target_P80_m * 1e6) + " um") << est({g.time_to_target_s.mean / 60, g.time_to_target_s.stderr_ / 60, 0})
     << " min" << (std::isfinite(g.time_to_target_s.mean) ? "" : " (not reached in ore.max_grind_time_h)") << "\n";
  if (continuous) os << label("capacity at that P80") << est(g.capacity_t_h) << " t/h (ore hold-up / residence time)\n";
  os << "  specific energy to it        " << est(g.specific_energy_kWh_t) << " kWh/t (net power " << num(w.net_power_W, 4) << " W)\n";
  if (continuous && o.feed_rate_t_h > 0)
    os << label("product P80 at " + num(o.feed_rate_t_h, 4) + " t/h") << num(w.P80_at_feed_rate_m * 1e6) << " um\n";
  os << label("grinding rate (-" + num(o.product_size_m * 1e6) + " um)") << est(g.grinding_rate_t_h) << " t/h "
     << (!continuous ? "at the start" : o.feed_rate_t_h > 0 ? "at the feed rate" : "at the capacity") << "\n";
  os << "  P80 against " << time_name << ":";
  for (std::size_t i = 0; i < w.states.size(); ++i)
    os << (i ? ", " : " ") << num(w.states[i].time_s / 60) << " min " << num(w.P80_m[i] * 1e6) << " um";
  os << "\n";
  os << "  class [um]          S [1/min]          feed [%]  at " << num(w.states.size() > 4 ? w.states[4].time_s / 60 : 0) << " min [%]\n";
  const std::size_t at = w.states.size() > 4 ? 4 : w.states.size() - 1;
  for (int i = 0; i < w.classes.size(); ++i) {
    std::vector<double> by_batch;
    for (const auto& s : g.S_per_s_by_batch) by_batch.push_back(s[static_cast<std::size_t>(i)] * 60);
    const dem::Estimate S = dem::batch_means(by_batch);
    std::ostringstream range;
    range << (i + 1 < w.classes.size() ? num(w.classes.lower_m(i) * 1e6, 4) : std::string("0")) << "-" << num(w.classes.upper_m[static_cast<std::size_t>(i)] * 1e6, 4);
    std::string r = range.str(), s = i + 1 < w.classes.size() ? core::format_estimate(w.kinetics.S_per_s[static_cast<std::size_t>(i)] * 60, S.stderr_, 3) : "(pan)";
    // each column at least its width and two spaces wider than its text, so that a long estimate
    // ("9.85e-04 ± 2.5e-06") never runs into the next column
    // padded in columns, not bytes: "±" is two bytes and one column, so byte padding set each row with a
    // standard error one column left of the "(pan)" row and the header
    const auto pad = [](std::string& text, std::size_t at_least) {
      const std::size_t n = core::display_columns(text);
      text.append(std::max(n + 2, at_least) - n, ' ');
    };
    std::string feed = num(w.feed[static_cast<std::size_t>(i)] * 100);
    r.resize(std::max<std::size_t>(r.size(), 18), ' ');
    pad(s, 19);
    pad(feed, 10);
    os << "  " << r << "  " << s << feed << num(w.states[at].mass_fraction[static_cast<std::size_t>(i)] * 100) << "\n";
  }
  os << "  PBM cost                     " << num(g.pbm_wall_s * 1e3) << " ms";
  if (dem_wall_s > 0) os << " (" << num(100 * g.pbm_wall_s / dem_wall_s, 2) << " % of the DEM run's " << num(dem_wall_s) << " s)";
  os << "\n";
  return os.str();
}

nlohmann::json grinding_json(const objectives::grinding::GrindingFigures& g, const dem::RunRecord& run) {
  const auto& w = g.window;
  nlohmann::json j;
  j["ore_hold_up_kg"] = g.setup.ore_mass_kg;
  j["ball_radius_m"] = g.setup.ball_radius_m;
  // the run's materials as the capture model took them: the spectra's material pairs are their indices
  nlohmann::json materials = nlohmann::json::array();
  for (const auto& m : g.setup.materials) materials.push_back({{"name", m.name}, {"role", role_name(m.role)}, {"radius_m", m.radius_m}});
  j["capture_materials"] = materials;
  auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  j["grind"] = w.continuous ? "continuous" : "batch";
  // continuous: the mean residence time
  j["time_to_target_s"] = finite(g.time_to_target_s.mean);
  j["time_to_target_stderr_s"] = finite(g.time_to_target_s.stderr_);
  if (w.continuous) {
    j["capacity_t_h"] = finite(g.capacity_t_h.mean);
    j["capacity_stderr_t_h"] = finite(g.capacity_t_h.stderr_);
    j["P80_at_feed_rate_m"] = finite(w.P80_at_feed_rate_m);
  }
  nlohmann::json classes = nlohmann::json::array();
  for (int i = 0; i < w.classes.size(); ++i)
    classes.push_back({{"upper_m", w.classes.upper_m[static_cast<std::size_t>(i)]}, {"S_per_s", w.kinetics.S_per_s[static_cast<std::size_t>(i)]},
                       {"feed_fraction", w.feed[static_cast<std::size_t>(i)]}});
  j["classes"] = classes;
  nlohmann::json states = nlohmann::json::array();
  for (std::size_t i = 0; i < w.states.size(); ++i)
    states.push_back({{w.continuous ? "residence_time_s" : "time_s", w.states[i].time_s}, {"P80_m", finite(w.P80_m[i])},
                      {"mass_fraction", w.states[i].mass_fraction}});
  j[w.continuous ? "continuous_grind" : "batch_grind"] = states;
  j["S_per_s_by_batch"] = g.S_per_s_by_batch;
  // no wall time here: the JSON of a run is the same bit for bit on any machine (the report prints the PBM's cost)
  nlohmann::json sp;
  sp["lo_J"] = run.collision_energy.lo_J;
  sp["bins_per_decade"] = run.collision_energy.bins_per_decade;
  sp["measured_time_s"] = run.measured_time_s;
  sp["mill_speed_rad_s"] = run.mill_speed_rad_s;
  sp["net_power_W"] = run.net_power_W.mean;
  sp["net_power_stderr_W"] = finite(run.net_power_W.stderr_);
  sp["window"] = histogram_json(run.collision_energy);
  nlohmann::json batches = nlohmann::json::array();
  for (const auto& h : run.collision_energy_by_batch) batches.push_back(histogram_json(h));
  sp["batches"] = batches;
  // the same collisions split by kind and material pair, which only a charge with ore media reads
  // (objectives/grinding/breakage_rates.hpp); in their own keys, so that a reader of the split by kind alone reads
  // the file as before, and only then, so that another run's file keeps its size
  if (run.collision_energy.material_count > 0 && g.setup.has_ore_media()) {
    sp["material_count"] = run.collision_energy.material_count;
    sp["window_by_kind_and_material_pair"] = joint_split_json(run.collision_energy);
    nlohmann::json joint_batches = nlohmann::json::array();
    for (const auto& h : run.collision_energy_by_batch) joint_batches.push_back(joint_split_json(h));
    sp["batches_by_kind_and_material_pair"] = joint_batches;
  }
  j["spectra"] = sp;
  return j;
}

dem::RunRecord spectra_from_json(const nlohmann::json& doc, const std::string& path) {
  const auto fail = [&](const std::string& key, const std::string& what) -> void {
    throw core::InputError(path + ": " + key + ": " + what + " (write the file with `liftopt evaluate CONFIG --json " + path + "`)");
  };
  if (!doc.is_object() || !doc.contains("grinding") || !doc["grinding"].is_object() || !doc["grinding"].contains("spectra"))
    fail("grinding.spectra", "missing: not an evaluation JSON with grinding figures");
  const nlohmann::json& sp = doc["grinding"]["spectra"];
  dem::RunRecord r;
  auto number = [&](const char* key) {
    if (!sp.contains(key) || !sp[key].is_number()) fail(std::string("grinding.spectra.") + key, "missing or not a number");
    return sp[key].get<double>();
  };
  r.collision_energy.lo_J = number("lo_J");
  r.collision_energy.bins_per_decade = static_cast<int>(number("bins_per_decade"));
  if (!(r.collision_energy.lo_J > 0) || r.collision_energy.bins_per_decade < 1) fail("grinding.spectra.lo_J", "not a histogram's bins");
  r.measured_time_s = number("measured_time_s");
  r.mill_speed_rad_s = number("mill_speed_rad_s");
  r.net_power_W.mean = number("net_power_W");
  r.net_power_W.stderr_ = sp.contains("net_power_stderr_W") && sp["net_power_stderr_W"].is_number() ? sp["net_power_stderr_W"].get<double>() : NAN;
  const auto pair_kind = [&](const std::string& name, const std::string& key) {
    for (int k = 0; k < dem::pair_kind_count; ++k)
      if (dem::pair_kind_names[static_cast<std::size_t>(k)] == name) return k;
    fail(key, "unknown pair kind");
    return -1;
  };
  const auto counts_of = [&](const nlohmann::json& list, const std::string& key) {
    if (!list.is_array()) fail(key, "not a list of counts");
    std::vector<std::uint64_t> counts;
    for (const auto& c : list) {
      if (!c.is_number_unsigned() && !(c.is_number_integer() && c.get<long long>() >= 0)) fail(key, "a count that is not a whole number >= 0");
      counts.push_back(c.get<std::uint64_t>());
    }
    return counts;
  };
  auto histogram = [&](const nlohmann::json& h, const std::string& key) {
    dem::EnergyHistogram e;
    e.lo_J = r.collision_energy.lo_J, e.bins_per_decade = r.collision_energy.bins_per_decade;
    if (!h.is_object()) fail(key, "not an object of pair kinds");
    for (auto it = h.begin(); it != h.end(); ++it)
      e.counts[static_cast<std::size_t>(pair_kind(it.key(), key + "." + it.key()))] = counts_of(it.value(), key + "." + it.key());
    return e;
  };
  // the joint split (a file written before it has none: material_count stays 0, and the grind takes every
  // collision for a ball nip, as the run's own evaluation then did)
  int materials = 0;
  if (sp.contains("material_count")) {
    const double n = number("material_count");
    if (!(n >= 1 && n <= 32767 && n == std::floor(n))) fail("grinding.spectra.material_count", "not a whole number from 1 to 32767");
    materials = static_cast<int>(n);
  }
  auto joint_split = [&](const nlohmann::json& j, const std::string& key, dem::EnergyHistogram& e) {
    e.size_joint_split(materials);
    if (!j.is_object()) fail(key, "not an object of pair kinds");
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string at = key + "." + it.key();
      const int q = pair_kind(it.key(), at);
      if (!it.value().is_array()) fail(at, "not a list of material pairs");
      for (std::size_t i = 0; i < it.value().size(); ++i) {
        const nlohmann::json& p = it.value()[i];
        const std::string pk = at + "[" + std::to_string(i) + "]";
        if (!p.is_object() || !p.contains("a") || !p.contains("b") || !p.contains("counts")) fail(pk, "not a material pair {a, b, counts}");
        const auto index = [&](const char* side) {
          const nlohmann::json& x = p[side];
          if (!x.is_number_integer() || x.get<long long>() < 0 || x.get<long long>() >= materials)
            fail(pk + "." + side, "not a material index from 0 to " + std::to_string(materials - 1));
          return static_cast<int>(x.get<long long>());
        };
        const int a = index("a"), b = index("b");
        e.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)][static_cast<std::size_t>(a * materials + b)] = counts_of(p["counts"], pk + ".counts");
      }
    }
  };
  if (!sp.contains("window")) fail("grinding.spectra.window", "missing");
  const dem::EnergyHistogram whole = histogram(sp["window"], "grinding.spectra.window");
  r.collision_energy.counts = whole.counts;
  if (materials > 0) {
    if (!sp.contains("window_by_kind_and_material_pair")) fail("grinding.spectra.window_by_kind_and_material_pair", "missing (the file gives material_count)");
    joint_split(sp["window_by_kind_and_material_pair"], "grinding.spectra.window_by_kind_and_material_pair", r.collision_energy);
  }
  if (sp.contains("batches")) {
    if (!sp["batches"].is_array()) fail("grinding.spectra.batches", "not a list");
    const nlohmann::json* joint = materials > 0 && sp.contains("batches_by_kind_and_material_pair") ? &sp["batches_by_kind_and_material_pair"] : nullptr;
    if (materials > 0 && (!joint || !joint->is_array() || joint->size() != sp["batches"].size()))
      fail("grinding.spectra.batches_by_kind_and_material_pair", "missing or not one entry per batch (" + std::to_string(sp["batches"].size()) + ")");
    for (std::size_t b = 0; b < sp["batches"].size(); ++b) {
      const std::string at = "[" + std::to_string(b) + "]";
      r.collision_energy_by_batch.push_back(histogram(sp["batches"][b], "grinding.spectra.batches" + at));
      if (joint) joint_split((*joint)[b], "grinding.spectra.batches_by_kind_and_material_pair" + at, r.collision_energy_by_batch.back());
    }
  }
  return r;
}

std::optional<std::vector<objectives::grinding::CaptureMaterial>> stored_capture_materials(const nlohmann::json& doc, const std::string& path) {
  using Role = objectives::grinding::CaptureMaterial::Role;
  if (!doc.is_object() || !doc.contains("grinding") || !doc["grinding"].is_object() || !doc["grinding"].contains("capture_materials"))
    return std::nullopt;
  const nlohmann::json& list = doc["grinding"]["capture_materials"];
  const std::string key = "grinding.capture_materials";
  const auto fail = [&](const std::string& at, const std::string& what) {
    throw core::InputError(path + ": " + at + ": " + what + " (write the file with `liftopt evaluate CONFIG --json " + path + "`)");
  };
  if (!list.is_array()) fail(key, "not a list of materials");
  std::vector<objectives::grinding::CaptureMaterial> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& m = list[i];
    const std::string at = key + "[" + std::to_string(i) + "]";
    if (!m.is_object() || !m.contains("name") || !m["name"].is_string() || !m.contains("role") || !m["role"].is_string() ||
        !m.contains("radius_m") || !m["radius_m"].is_number() || !(m["radius_m"].get<double>() >= 0))
      fail(at, "not a material {name, role, radius_m >= 0}");
    objectives::grinding::CaptureMaterial c;
    c.name = m["name"].get<std::string>();
    c.radius_m = m["radius_m"].get<double>();
    const std::string role = m["role"].get<std::string>();
    if (role == "ore") c.role = Role::ore;
    else if (role == "balls") c.role = Role::balls;
    else if (role == "wall") c.role = Role::wall;
    else fail(at + ".role", "unknown value (got \"" + role + "\"; allowed: balls, ore, wall)");
    out.push_back(c);
  }
  return out;
}

}  // namespace liftopt::study
