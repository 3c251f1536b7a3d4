#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/config.hpp"
#include "study/read_spec.hpp"
#include "app/commands.hpp"
#include "study/evaluation.hpp"
#include "study/evaluation_json.hpp"
#include "study/ore.hpp"
#include "app/canvas.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "app/pictures.hpp"
#include "app/grinding_plots.hpp"
#include "app/vtk.hpp"
#include "core/error.hpp"
#include "geometry/mesh.hpp"

namespace liftopt::app {

std::vector<DesignLine> read_design_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot read the design file");
  std::vector<DesignLine> lines;
  std::vector<std::string> problems;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto hash = line.find('#');
    if (hash != std::string::npos && line.find('"') == std::string::npos) line.erase(hash);
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      problems.push_back(path + ":" + std::to_string(number) + ": expected `section.key = value` (got \"" + line + "\")");
      continue;
    }
    auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t\r\""), b = s.find_last_not_of(" \t\r\"");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    std::string key = trim(line.substr(0, eq));
    std::string value = line.substr(eq + 1);
    const auto v0 = value.find_first_not_of(" \t"), v1 = value.find_last_not_of(" \t\r");
    value = v0 == std::string::npos ? "" : value.substr(v0, v1 - v0 + 1);
    const std::string where = path + ":" + std::to_string(number);
    try {
      lines.push_back({where, {key, parse_setting_value(where + ": " + key + "=" + value, value)}, key + "=" + value});
    } catch (const core::InputError& e) {
      for (const auto& p : e.problems()) problems.push_back(p);
    }
  }
  if (!problems.empty()) throw core::InputError(problems);
  return lines;
}

namespace {

std::string mill_caption(const study::MillSpec& c, int balls) {
  std::ostringstream os;
  if (c.lifter_count() == 0) os << "plain shell";
  bool first = true, helical = false;
  for (const study::LiftersSpec& L : c.lifter_rows) {
    if (L.count == 0) continue;
    os << (first ? "" : " + ") << L.count << " " << L.profile << " lifters " << core::format_number(geometry::profile_height_m(L.shape) * 1e3, 3)
       << " x " << core::format_number(geometry::profile_width_m(L.shape) * 1e3, 3) << " mm";
    first = false;
    helical = helical || std::isfinite(L.helical_pitch_m);
  }
  os << (helical ? " (helical: section at mid-length)" : "");
  os << ", D = " << core::format_number(c.mill.diameter_m * 1e3, 4) << " mm, " << balls << " balls, seen from +z";
  return os.str();
}

void write_pictures(const EvaluateOptions& o, const study::MillSpec& c, const study::Evaluation& e) {
  const dem::RunRecord& r = e.run;
  const geometry::MillGeometry mill = c.mill_geometry();
  const std::string speed = core::format_number(c.mill.speed_rpm, 3) + " rpm (" + core::format_number(c.mill.speed_fraction_critical, 2) +
                            " of critical)";
  if (!o.snapshot_path.empty()) {
    const std::vector<std::string> paths = frame_paths(o.snapshot_path, static_cast<int>(r.frames.size()));
    SnapshotCaption caption;
    caption.subtitle = mill_caption(c, r.particles);
    caption.speed_scale_max_m_s = speed_scale_max_m_s(r.frames);
    for (std::size_t k = 0; k < r.frames.size(); ++k) {
      caption.title = "t = " + core::format_number(r.spinup_time_s + r.frames[k].time_s, 4) + " s after start-up, " + speed;
      write_snapshot_picture(paths[k], mill, r.frames[k], caption);
    }
    std::cout << "  wrote " << paths.size() << " snapshot picture" << (paths.size() == 1 ? "" : "s") << ": " << paths.front()
              << (paths.size() > 1 ? " ... " + paths.back() : "") << "\n";
  }
  if (!o.plots_dir.empty()) {
    const std::filesystem::path dir(o.plots_dir);  // created before the run
    const std::string what = core::format_number(c.mill.diameter_m * 1e3, 4) + " mm mill, " + speed;
    write_time_series_plot((dir / "power_energy.png").string(), r, "Net power and kinetic energy, " + what);
    std::vector<std::string> material_names;
    for (const auto& m : e.mill_case.scene.materials) material_names.push_back(m.name);
    write_collision_spectrum_plot((dir / "collision_spectrum.png").string(), r, "Collision-energy spectrum, " + what, material_names);
    std::cout << "  wrote " << (dir / "power_energy.png").string() << " and " << (dir / "collision_spectrum.png").string() << "\n";
    if (e.objectives.grinding) {
      write_grinding_passing_plot((dir / "grinding_passing.png").string(), *e.objectives.grinding, grind_title(*e.objectives.grinding) + ", " + what);
      write_breakage_rate_plot((dir / "breakage_rates.png").string(), *e.objectives.grinding, "Breakage rates from the collision spectra, " + what);
      std::cout << "  wrote " << (dir / "grinding_passing.png").string() << " and " << (dir / "breakage_rates.png").string() << "\n";
    }
  }
  if (!o.vtk_dir.empty()) {
    std::vector<std::string> names;
    for (const auto& m : e.mill_case.scene.materials) names.push_back(m.name);
    const VtkSeries v = write_vtk_series(o.vtk_dir, r.frames, r.spinup_time_s, geometry::mill_mesh(mill), names);
    std::cout << "  wrote " << core::counted(static_cast<long long>(v.particle_files.size()), "ParaView frame", "ParaView frames")
              << " (particles_NNN.vtp, mill_NNN.vtp) and " << v.collection_file
              << "\n";
  }
}

}  // namespace

int run_evaluate(const EvaluateOptions& o) {
  // The design file's keys first, then every --set on top of them.
  study::SpecSource source = load_config_source(o.config);
  if (!o.design_file.empty())
    for (const DesignLine& line : read_design_file(o.design_file))
      // named as the file writes the value: its literal() would show 0.008 as 0.0080000000000000002
      study::set_value(source, line.value.key, line.value.value, line.where + ": " + line.text);
  const study::MillSpec config = study::read_spec(apply_overrides(std::move(source), o.overrides));
  for (const auto& w : config.warnings) std::cerr << "liftopt: " << w << '\n';
  study::check_stop_targets_reachable(config);  // a target its lifters' batches can never meet
  // Output paths are checked before the run, so a typo costs no DEM time.
  // Several frames go to FILE-000.EXT, FILE-001.EXT, ...: those are the files that must be writable.
  if (!o.snapshot_path.empty())
    for (const auto& path : frame_paths(o.snapshot_path, o.snapshots)) core::check_output_path("--snapshot", path, {".png", ".svg"});
  core::check_output_path("--json", o.json_path, {".json"});
  core::check_output_path("--csv", o.csv_path, {".csv"});
  core::check_output_folder("--plots", o.plots_dir);
  core::check_output_folder("--vtk", o.vtk_dir);
  const bool frames = !o.snapshot_path.empty() || !o.vtk_dir.empty();
  if (o.snapshots > 1 && !frames)
    throw core::InputError("--snapshots " + std::to_string(o.snapshots) + ": no frames are drawn without --snapshot FILE or --vtk DIR");
  // Every output checked: only now are the folders made, so a refused one leaves none behind.
  core::prepare_output_folder("--plots", o.plots_dir);
  core::prepare_output_folder("--vtk", o.vtk_dir);
  // Progress goes to stderr off a terminal too (batch jobs, notebooks), as plain lines a log can hold.
  study::ProgressOptions progress;
  progress.mode = o.quiet ? study::ProgressOptions::Mode::none : o.progress ? study::ProgressOptions::Mode::lines : study::ProgressOptions::Mode::automatic;
  progress.line_interval_s = o.progress_interval_s;
  const study::Evaluation e = study::evaluate_config(config, progress, frames ? o.snapshots : 0);
  std::cout << study::evaluation_report(config, e);
  if (e.objectives.grinding) std::cout << study::grinding_report(*e.objectives.grinding, e.run.wall_seconds);
  if (!o.json_path.empty()) {
    core::write_file_atomically(o.json_path, study::evaluation_document(config, e).dump(2) + "\n");
  }
  if (!o.csv_path.empty()) core::write_file_atomically(o.csv_path, study::time_series_csv(e));
  write_pictures(o, config, e);
  // The figures and files are kept for diagnosis, but a run whose energy books do not close went numerically
  // wrong (a step too long for the contacts, lost contacts): exit 3, as for any failed run, unless allowed.
  const study::EnergyCheck energy = study::check_energy_balance(config, e.run);
  return energy.ok || energy.allowed ? 0 : 3;
}

}  // namespace liftopt::app
