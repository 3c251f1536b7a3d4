#include "study/interactions.hpp"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/text.hpp"

namespace liftopt::study {

std::vector<PairInRun> pairs_in_run(const dem::Scene& s) {
  std::set<int> balls;
  for (const dem::MediaClass& m : s.media) balls.insert(m.material);
  for (const dem::Particle& p : s.particles) balls.insert(p.material);
  std::map<std::pair<int, int>, PairInRun> pairs;  // by material index: the materials are in name order
  auto add = [&](int a, int b, const char* contact) {
    PairInRun& p = pairs[{std::min(a, b), std::max(a, b)}];
    if (std::find(p.contacts.begin(), p.contacts.end(), contact) == p.contacts.end()) p.contacts.emplace_back(contact);
  };
  for (int a : balls)
    for (int b : balls)
      if (a <= b) add(a, b, "ball-ball");
  if (s.mill) {
    const bool lids = !s.mill->geometry.periodic_axial;
    for (int a : balls) {
      add(a, s.mill->shell_material, "ball-shell");
      for (std::size_t r = 0; r < s.mill->geometry.lifter_rows.size(); ++r)  // each row's own material
        if (s.mill->geometry.lifter_rows[r].count > 0) add(a, s.mill->row_material(r), "ball-lifter");
      if (lids) add(a, s.mill->lid_material, "ball-lid");
    }
  }
  for (const dem::Plane& pl : s.planes)
    for (int a : balls) add(a, pl.material, "ball-plane");
  std::vector<PairInRun> out;
  for (auto& [ab, p] : pairs) {
    p.pair = s.materials[ab.first].name + "/" + s.materials[ab.second].name;
    p.constants = dem::pair_properties(s, ab.first, ab.second);
    out.push_back(std::move(p));
  }
  return out;
}

namespace {
const char* source(bool from_table) { return from_table ? "table" : "rule"; }
}  // namespace

nlohmann::json pairs_json(const dem::Scene& s) {
  const bool linear = std::holds_alternative<dem::Linear>(s.contact);
  nlohmann::json out = nlohmann::json::array();
  for (const PairInRun& p : pairs_in_run(s)) {
    const dem::PairProperties& c = p.constants;
    nlohmann::json j{{"pair", p.pair},
                     {"contacts", p.contacts},
                     {"friction", c.friction},
                     {"friction_source", source(c.friction_from_table)},
                     {"restitution", c.restitution},
                     {"restitution_source", source(c.restitution_from_table)},
                     {"rolling_friction", c.rolling_friction},
                     {"rolling_friction_source", source(c.rolling_friction_from_table)}};
    if (linear) {
      j["kn_N_m"] = c.kn_N_m, j["kn_source"] = source(c.kn_from_table);
      j["ks_N_m"] = c.ks_N_m, j["ks_source"] = source(c.ks_from_table);
    } else {
      j["effective_youngs_modulus_Pa"] = c.effective_youngs_modulus_Pa;
      j["effective_shear_modulus_Pa"] = c.effective_shear_modulus_Pa;
    }
    out.push_back(j);
  }
  return out;
}

std::string pairs_report(const dem::Scene& s) {
  const bool linear = std::holds_alternative<dem::Linear>(s.contact);
  const auto g = [](double x) { return core::format_general(x, 4); };
  std::ostringstream os;
  os << "  material pairs (table: an [interactions] row; rule: the smaller of the two materials' values"
     << (linear ? ", stiffness in series" : ", E* and G* from the two materials") << "):\n";
  for (const PairInRun& p : pairs_in_run(s)) {
    const dem::PairProperties& c = p.constants;
    std::string contacts;
    for (const auto& k : p.contacts) contacts += (contacts.empty() ? "" : ", ") + k;
    os << "    " << p.pair << " (" << contacts << "): friction " << g(c.friction) << " (" << source(c.friction_from_table)
       << "), restitution " << g(c.restitution) << " (" << source(c.restitution_from_table) << "), rolling friction "
       << g(c.rolling_friction) << " (" << source(c.rolling_friction_from_table) << "), ";
    if (linear)
      os << "kn " << g(c.kn_N_m) << " N/m (" << source(c.kn_from_table) << "), ks " << g(c.ks_N_m) << " N/m ("
         << source(c.ks_from_table) << ")\n";
    else
      os << "E* " << g(c.effective_youngs_modulus_Pa) << " Pa, G* " << g(c.effective_shear_modulus_Pa) << " Pa\n";
  }
  return os.str();
}

}  // namespace liftopt::study
