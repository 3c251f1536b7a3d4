#pragma once
#include "dem/run_record.hpp"
#include "objectives/grinding/grinding.hpp"
#include "objectives/mill_objectives.hpp"
#include "study/spec.hpp"

/// The grinding figures of a config's run: what the charge gives the capture model (objectives/grinding).
namespace liftopt::study {

/// The capture setup of `config`'s charge: the number-mean radius of its balls, and the ore hold-up M: the placed
/// ore media's mass when the charge has ore, else the ore that fills ore.interstitial_filling (U) of the ball bed's
/// voids as a bed of voidage 0.4, M = 0.4 U V_balls rho_ore (V_balls the solid volume of the balls; bed voidage 0.4
/// as media.*.interstitial_filling takes it).
objectives::grinding::CaptureSetup capture_setup(const MillSpec& config);

/// Sets the grinding figures of `o` from `run` of `config` (left NaN for a charge without balls).
void add_grinding(objectives::MillObjectives& o, const MillSpec& config, const dem::RunRecord& run);

}  // namespace liftopt::study

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace liftopt::study {

/// The ore's settings as resolved_config_json holds them (SI units, as objectives::grinding::Ore has them).
nlohmann::json ore_json(const objectives::grinding::Ore& ore);

/// The grinding section of a report: the ore, the time, specific energy and rate with their standard errors, P80
/// against time, S_i and the size distributions per class, and the PBM's cost against `dem_wall_s` (0: not shown).
std::string grinding_report(const objectives::grinding::GrindingFigures& g, double dem_wall_s);

/// The grinding figures as JSON, with what `grind --from` needs to redo them for another ore: the run's collision
/// spectra (whole window and per batch), the window, speed and net power.
nlohmann::json grinding_json(const objectives::grinding::GrindingFigures& g, const dem::RunRecord& run);

/// The part of a run that grinding_figures reads, from an evaluation JSON written with grinding_json under
/// "grinding" (`path` for messages). Throws core::InputError naming the file and the key.
/// A file written before the split by kind and material pair gives a record whose collision_energy.material_count
/// is 0 (objectives/grinding then takes every collision for a ball nip).
dem::RunRecord spectra_from_json(const nlohmann::json& evaluation, const std::string& path);

/// The stored run's materials as its capture model took them (grinding.capture_materials; the indices of the
/// spectra's material pairs), or nothing for a file written before them.
std::optional<std::vector<objectives::grinding::CaptureMaterial>> stored_capture_materials(const nlohmann::json& evaluation,
                                                                                          const std::string& path);

}  // namespace liftopt::study
