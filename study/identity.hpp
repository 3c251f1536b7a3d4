#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "study/spec.hpp"

/// A checked MillSpec as JSON: every setting after the defaults, the file and the --set overrides are applied.
namespace liftopt::study {

/// Every field of `c` (mill, lifters with the chosen profile's dimensions, media, materials, contact, run and
/// search), in SI units as the config reader holds them: an absent optional is null, an infinite value (a
/// straight lifter's helical pitch) the string "infinity". The file path and the warnings are not settings and
/// are left out.
nlohmann::json resolved_config_json(const MillSpec& c);

/// The settings that decide a DEM evaluation's result, flattened to "config.mill.speed_rpm" -> "71" (JSON
/// text): resolved_config_json without search.budget, search.batch and search.initial_designs (how long a
/// search runs and how it starts may change when it is resumed) and run.max_particle_steps (a limit checked before
/// a run starts).
std::map<std::string, std::string> evaluation_identity(const MillSpec& c);

}  // namespace liftopt::study
