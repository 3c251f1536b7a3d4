// liftopt grind: the grinding model (population balance with breakage rates from the collision spectra) for the
// ore of a config, from a stored evaluation's spectra (--from) or from a fresh DEM run.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "app/grinding_plots.hpp"
#include "core/error.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "study/evaluation.hpp"
#include "study/ore.hpp"
#include "study/read_spec.hpp"

namespace liftopt::app {

namespace {

void write_plots(const GrindOptions& o, const objectives::grinding::GrindingFigures& g) {
  if (o.plots_dir.empty()) return;
  const std::filesystem::path dir(o.plots_dir);
  write_grinding_passing_plot((dir / "grinding_passing.png").string(), g, grind_title(g));
  write_breakage_rate_plot((dir / "breakage_rates.png").string(), g, "Breakage rates from the collision spectra");
  std::cout << "  wrote " << (dir / "grinding_passing.png").string() << " and " << (dir / "breakage_rates.png").string() << "\n";
}

}  // namespace

int run_grind(const GrindOptions& o) {
  const study::MillSpec config = study::read_spec(load_config_source(o.config, o.overrides));
  for (const auto& w : config.warnings) std::cerr << "liftopt: " << w << '\n';
  core::check_output_path("--json", o.json_path, {".json"});
  core::check_output_folder("--plots", o.plots_dir);
  // the ore to grind is the user's: a config without [ore] (or --set ore.KEY) names none, and the defaults are a
  // stated typical ore, not a prediction for theirs (study/ore.cpp)
  if (!config.ore_given)
    throw core::InputError(config.path + ": grind needs an [ore] table (or --set ore.KEY=VALUE for the defaults of docs/config.md "
                           "with a change): the config names no ore");
  objectives::grinding::CaptureSetup setup = study::capture_setup(config);
  if (o.from_json.empty()) {
    // no stored run: the DEM first (with its own checks), then the same grind
    study::ProgressOptions progress;
    progress.mode = o.quiet ? study::ProgressOptions::Mode::none : study::ProgressOptions::Mode::automatic;
    const study::Evaluation e = study::evaluate_config(config, progress, 0);
    if (!e.objectives.grinding) throw core::InputError(config.path + ": the charge has no grinding balls: nothing to grind with");
    std::cout << study::grinding_report(*e.objectives.grinding, e.run.wall_seconds);
    core::prepare_output_folder("--plots", o.plots_dir);
    write_plots(o, *e.objectives.grinding);
    if (!o.json_path.empty()) core::write_file_atomically(o.json_path, study::grinding_json(*e.objectives.grinding, e.run).dump(2) + "\n");
    return 0;
  }
  std::ifstream in(o.from_json);
  if (!in) throw core::InputError(o.from_json + ": cannot read the evaluation JSON (--from)");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw core::InputError(o.from_json + ": not JSON (" + e.what() + ")");
  }
  const dem::RunRecord run = study::spectra_from_json(doc, o.from_json);
  // the spectra's material pairs are the stored run's materials: those, whatever the config says now
  const int stored_materials = run.collision_energy.material_count;
  if (const auto stored = study::stored_capture_materials(doc, o.from_json)) {
    if (stored_materials > 0 && static_cast<int>(stored->size()) != stored_materials)
      throw core::InputError(o.from_json + ": grinding.capture_materials: " + std::to_string(stored->size()) + " materials for spectra of " +
                             std::to_string(stored_materials) + " (grinding.spectra.material_count): not one run's (write the file with "
                             "`liftopt evaluate CONFIG --json " + o.from_json + "`)");
    const auto same = [](const objectives::grinding::CaptureMaterial& a, const objectives::grinding::CaptureMaterial& b) {
      return a.name == b.name && a.role == b.role && std::abs(a.radius_m - b.radius_m) <= 1e-9 * std::max(a.radius_m, b.radius_m);
    };
    if (!std::equal(stored->begin(), stored->end(), setup.materials.begin(), setup.materials.end(), same))
      std::cerr << "liftopt: warning: " << o.from_json << ": its materials (their names, ball or ore media, and media sizes) differ from "
                << config.path << "'s: the stored run's are used for the capture\n";
    setup.materials = *stored;
  } else if (stored_materials > 0 && static_cast<int>(setup.materials.size()) != stored_materials) {
    throw core::InputError(o.from_json + ": grinding.capture_materials: missing, and " + config.path + " has " +
                           std::to_string(setup.materials.size()) + " materials for spectra of " + std::to_string(stored_materials) +
                           " (write the file with `liftopt evaluate CONFIG --json " + o.from_json + "`)");
  }
  if (stored_materials == 0 && setup.has_ore_media())
    std::cerr << "liftopt: warning: " << o.from_json << ": its spectra are split by pair kind only (a file written before the split by "
              << "material pair): every collision is taken for a ball nip, ball-ore and ore-ore ones too, as that run's own "
              << "evaluation did; evaluate " << config.path << " again for the ore media's own capture\n";
  // the spectra were made by the stored run's balls: their size, whatever the config's charge says now
  const double stored_radius = doc["grinding"].value("ball_radius_m", 0.0);
  if (stored_radius > 0) {
    if (std::abs(stored_radius - setup.ball_radius_m) > 1e-9 * stored_radius)
      std::cerr << "liftopt: warning: " << o.from_json << ": its balls' mean diameter " << core::format_number(stored_radius * 2e3, 4)
                << " mm differs from " << config.path << "'s " << core::format_number(setup.ball_radius_m * 2e3, 4)
                << " mm: the stored run's is used for the capture\n";
    setup.ball_radius_m = stored_radius;
  }
  // and its ore hold-up: the spectra are that charge's collisions, and the rates are the mass they nip over the
  // hold-up M (objectives/grinding/breakage_rates.hpp, step 4), so only the stored M goes with them. A config
  // whose hold-up differs (an edited charge, --set ore.interstitial_filling) is told so, not silently applied:
  // another hold-up needs its own DEM run.
  const double stored_hold_up = doc["grinding"].value("ore_hold_up_kg", 0.0);
  if (stored_hold_up > 0) {
    if (std::abs(stored_hold_up - setup.ore_mass_kg) > 1e-9 * stored_hold_up)
      std::cerr << "liftopt: warning: " << o.from_json << ": its ore hold-up " << core::format_number(stored_hold_up, 4) << " kg differs from "
                << config.path << "'s " << core::format_number(setup.ore_mass_kg, 4)
                << " kg: the stored run's is used (its spectra went with it; evaluate the changed charge for another hold-up)\n";
    setup.ore_mass_kg = stored_hold_up;
  } else {
    std::cerr << "liftopt: warning: " << o.from_json << ": it does not say its ore hold-up (grinding.ore_hold_up_kg): " << config.path
              << "'s " << core::format_number(setup.ore_mass_kg, 4) << " kg is used and may not be the run's\n";
  }
  if (!(setup.ore_mass_kg > 0) || !(setup.ball_radius_m > 0))
    throw core::InputError(config.path + ": the charge has no grinding balls: nothing to grind with");
  const objectives::grinding::GrindingFigures g = objectives::grinding::grinding_figures(config.ore, setup, run);
  std::cout << study::grinding_report(g, 0);
  core::prepare_output_folder("--plots", o.plots_dir);
  write_plots(o, g);
  if (!o.json_path.empty()) core::write_file_atomically(o.json_path, study::grinding_json(g, run).dump(2) + "\n");
  return 0;
}

}  // namespace liftopt::app
