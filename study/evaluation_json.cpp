#include "study/evaluation_json.hpp"

#include <nlohmann/json.hpp>

#include "study/ore.hpp"

namespace liftopt::study {

nlohmann::json evaluation_document(const MillSpec& config, const Evaluation& e) {
  nlohmann::json j = evaluation_json(config, e);
  if (e.objectives.grinding) j["grinding"] = grinding_json(*e.objectives.grinding, e.run);
  return j;
}

}  // namespace liftopt::study
