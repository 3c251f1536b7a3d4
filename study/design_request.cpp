#include "study/design_request.hpp"

#include <filesystem>

#include "optimizer/archive.hpp"
#include "study/identity.hpp"
#include "study/read_spec.hpp"

namespace liftopt::study {

nlohmann::json design_request_json(const SpecSource& base, const MillSpace& space, const optimizer::Design& d,
                                   std::uint64_t seed, const std::vector<std::string>& archive_objectives) {
  const std::vector<KeyValue> values = design_values(space, d);
  nlohmann::json set = nlohmann::json::array();
  for (const auto& v : values) set.push_back(v.text());
  MillSpec c = read_spec_with(base, values, "design");
  c.run.seed = seed;
  nlohmann::json j;
  j["liftopt"] = optimizer::liftopt_build();
  j["seed"] = seed;
  j["objectives"] = archive_objectives;
  j["design"] = nlohmann::json::parse(space.space.to_json(d));
  j["set"] = std::move(set);
  j["config"] = base.file.empty() ? nlohmann::json(nullptr)
                                  : nlohmann::json(std::filesystem::absolute(base.file).lexically_normal().string());
  j["resolved_config"] = resolved_config_json(c);
  return j;
}

}  // namespace liftopt::study
