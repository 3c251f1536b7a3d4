#pragma once
#include <string>
#include <utility>
#include <vector>

#include "app/config.hpp"
#include "study/spec.hpp"

/// The liftopt configuration file (TOML): what is read, with its units, defaults and checks. toml++ stays inside
/// config.cpp. Every problem is reported as `file:line:col: key: what is wrong (got X; allowed Y)`, all of them at
/// once, through core::InputError.
namespace liftopt::app {

/// Reads and checks `path`, after applying `overrides` ("section.key=value", TOML value syntax; a bare word is
/// taken as a string). Throws core::InputError listing every problem.
study::MillSpec load_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// The lifter profiles that use a config key (e.g. "lifters.top_width_m" -> {"trapezoidal"}); empty when the key is
/// not profile-specific. The search makes such keys conditional on the profile.
std::vector<std::string> profiles_using_key(const std::string& key);

/// The objective names liftopt knows, with their units.
const std::vector<std::pair<std::string, std::string>>& known_objectives();

}  // namespace liftopt::app
