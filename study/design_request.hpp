#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer/design_space.hpp"
#include "study/document.hpp"
#include "study/search_space.hpp"

/// The design request document: one design as a simulation outside liftopt receives it (written to a file for
/// an external evaluator command, printed by `liftopt ask`). Its answer is optimizer/result_document.hpp's.
///
///     {"liftopt": "0.2.0+3894d39abcd1", "seed": 8817, "objectives": ["net_power:min", "kinetic_energy:max"],
///      "design": {"lifters.count": 8, "lifters.height_m": 0.05},
///      "set": ["lifters.count=8", "lifters.height_m=0.050000000000000003"],
///      "config": "/abs/path/mill.toml", "resolved_config": {...every setting, SI units...}}
///
/// "design" is the design as the archive stores it; "set" the same settings as `--set` texts (so a driver can
/// run `liftopt geometry CONFIG --set ... --stl` for its own simulator); "resolved_config" every setting of the
/// mill with the design applied (study/identity.hpp resolved_config_json). The caller adds what only it knows:
/// the request's "id" and, for an external command, its "work_dir".
namespace liftopt::study {

nlohmann::json design_request_json(const SpecSource& base, const MillSpace& space, const optimizer::Design& d,
                                   std::uint64_t seed, const std::vector<std::string>& archive_objectives);

}  // namespace liftopt::study
