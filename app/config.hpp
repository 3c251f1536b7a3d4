#pragma once
#include <string>
#include <utility>
#include <vector>

#include "app/config.hpp"
#include "study/document.hpp"
#include "study/spec.hpp"

/// The liftopt configuration file: TOML read into the study's typed settings (study/document.hpp) and checked
/// by study::read_spec. toml++ stays inside config.cpp.
namespace liftopt::app {

/// Reads and checks `path`, after applying `overrides` ("section.key=value", TOML value syntax; a bare word is
/// taken as a string). Throws core::InputError listing every problem.
study::MillSpec load_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// The settings of `path` with `overrides` applied, before they are checked: what a search, a sweep or a
/// calibration sets its designs on top of (study::read_spec_with). Throws core::InputError for a file that cannot
/// be read or an override that cannot be applied.
study::SpecSource load_config_source(const std::string& path, const std::vector<std::string>& overrides = {});

/// `source` with `overrides` ("KEY=VALUE" as --set takes them) applied in order.
study::SpecSource apply_overrides(study::SpecSource source, const std::vector<std::string>& overrides);

/// A setting's value given as text on the command line (`--set`, `--grid`, a measured setup's cell): TOML value
/// syntax (8, 0.012, inf, "text", true), or a bare word taken as a string (rectangular). Throws core::InputError
/// starting with `spec` for something that starts like a number and is not one.
study::Node parse_setting_value(const std::string& spec, const std::string& text);

}  // namespace liftopt::app
