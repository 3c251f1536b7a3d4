#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "dem/interaction.hpp"
#include "dem/scene.hpp"

/// The material pairs a mill run's contacts occur between, with the constants each uses and where they came
/// from (the interaction table's row or the mixing rule), for the evaluation's report and JSON.
namespace liftopt::study {

struct PairInRun {
  std::string pair;                   ///< "A/B", the two material names in name order
  std::vector<std::string> contacts;  ///< "ball-ball", "ball-shell", "ball-lifter", "ball-lid" where it occurs
  dem::PairProperties constants;
};

/// Every material pair of the scene's contacts: ball-ball of each pair of media materials, ball-shell, ball-lifter
/// (with lifters) and ball-lid (with lids) of each media material; in name order of the pair.
std::vector<PairInRun> pairs_in_run(const dem::Scene& scene);

/// The pairs as JSON: pair, contacts, friction, restitution, rolling_friction, each with its "_source" ("table" or
/// "rule"), and kn_N_m, ks_N_m (linear, with sources) or effective_youngs_modulus_Pa, effective_shear_modulus_Pa.
nlohmann::json pairs_json(const dem::Scene& scene);

/// The pairs as report lines.
std::string pairs_report(const dem::Scene& scene);

}  // namespace liftopt::study
