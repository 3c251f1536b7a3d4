#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "app/canvas.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "app/pictures.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/mesh.hpp"
#include "geometry/properties.hpp"
#include "geometry/validity.hpp"

namespace liftopt::app {

int run_geometry(const GeometryOptions& o) {
  const study::MillSpec config = load_config(o.config, o.overrides);
  // Outputs are checked before anything is meshed or written.
  core::check_output_path("--stl", o.stl_path, {".stl"});
  core::check_output_path("--picture", o.picture_path, {".png", ".svg"});
  // Facets per circle grow as pi / sqrt(2 tol / R): 1e-6 m already gives about 860 on a 250 mm shell and a
  // mesh of a few MB, far finer than any DEM or CAD use needs; 1e-12 m ran for minutes.
  const double chord_floor_m = std::max(1e-6, 1e-6 * config.mill.diameter_m);
  if (!(o.chord_tolerance_m >= chord_floor_m))
    throw core::InputError("--chord-tolerance " + core::format_number(o.chord_tolerance_m, 3) + ": below the floor of " +
                           core::format_number(chord_floor_m, 3) + " m (allowed: >= max(1e-6 m, 1e-6 x the mill diameter))");
  for (const auto& w : config.warnings) std::cerr << "liftopt: " << w << '\n';
  const geometry::MillGeometry mill = config.mill_geometry();
  const geometry::Verdict verdict = geometry::check_validity(mill, config.validity_limits());

  std::ostringstream os;
  os << "liftopt geometry " << config.path << "\n";
  os << "  mill: inner diameter " << core::format_number(mill.diameter_m * 1e3) << " mm, length " << core::format_number(mill.length_m * 1e3)
     << " mm, " << (mill.periodic_axial ? "periodic axial slice" : "closed by two lids") << "\n";
  const bool rows = config.lifter_rows_given;  // [[lifters]]: each row named
  if (mill.lifter_count() == 0) os << "  lifters: none (plain shell)\n";
  for (std::size_t i = 0; i < mill.lifter_rows.size(); ++i) {
    const geometry::LifterLayout& L = mill.lifter_rows[i];
    if (L.count == 0) continue;
    os << "  lifters" << (rows ? " row " + L.name : std::string()) << ": " << L.count << " x " << config.lifter_rows[i].profile << ", "
       << (L.is_helical() ? "helical, pitch " + core::format_number(L.helical_pitch_m) + " m" : "straight")
       << ", first at " << core::format_number(core::rad_to_deg(L.first_lifter_angle_rad)) << " deg\n";
  }
  const bool ok = verdict.valid();
  os << "  verdict: " << (ok ? "valid" : "INVALID") << "\n";
  for (const auto& f : verdict.findings)
    os << "    " << (f.severity == geometry::Severity::error ? "error" : "warning") << " [" << f.rule << "] " << f.message << "\n";

  if (ok) {
    const geometry::MillProperties p = geometry::mill_properties(mill);
    auto line = [&](const std::string& name, const std::string& value, const std::string& unit) {
      os << "  " << std::left << std::setw(40) << name << std::setw(14) << value << unit << "\n";
    };
    if (mill.lifter_count() > 0 && rows) {
      // every row's own lifter, then the whole liner
      for (const geometry::LifterRowProperties& r : p.rows) {
        os << "  row " << r.name << " (" << r.count << " lifters)\n";
        line("  lifter height", core::format_number(r.lifter_height_m * 1e3), "mm");
        line("  lifter base width", core::format_number(r.lifter_width_m * 1e3), "mm");
        line("  cross-section of one (profile)", core::format_number(r.profile_area_m2 * 1e6), "mm2");
        line("    of which above the shell", core::format_number(r.exposed_area_m2 * 1e6), "mm2");
        line("  leading face angle (from radial)", core::format_number(core::rad_to_deg(r.leading_face_angle_rad)), "deg");
        line("  trailing face angle (from radial)", core::format_number(core::rad_to_deg(r.trailing_face_angle_rad)), "deg");
        if (r.mass_per_lifter_kg > 0) line("  mass of one lifter", core::format_number(r.mass_per_lifter_kg), "kg");
      }
      line("lifter area ratio (seed 002)", core::format_number(100 * p.lifter_area_ratio), "% of the mill cross-section");
      const std::string between = p.gap_row_before < 0 ? std::string()
                                  : " (" + mill.lifter_rows[p.gap_row_before].shown_name() + "-" +
                                        mill.lifter_rows[p.gap_row_after].shown_name() + ")";
      line("narrowest bare shell" + between, core::format_number(p.gap_at_shell_m * 1e3), "mm");
      line("  as a chord", core::format_number(p.gap_chord_at_shell_m * 1e3), "mm");
      if (p.total_lifter_mass_kg > 0) {
        line("mass of all lifters", core::format_number(p.total_lifter_mass_kg), "kg");
        line("lifter mass per metre of mill", core::format_number(p.mass_per_length_kg_m), "kg/m");
      }
    } else if (mill.lifter_count() > 0) {
      const geometry::LifterLayout& only = mill.lifter_rows.front();
      line("lifter height", core::format_number(p.lifter_height_m * 1e3), "mm");
      line("lifter base width", core::format_number(p.lifter_width_m * 1e3), "mm");
      line("cross-section of one lifter (profile)", core::format_number(p.profile_area_m2 * 1e6), "mm2");
      line("  of which above the shell", core::format_number(p.exposed_area_m2 * 1e6), "mm2");
      line("lifter area ratio (seed 002)", core::format_number(100 * p.lifter_area_ratio), "% of the mill cross-section");
      line("leading face angle (from radial)", core::format_number(core::rad_to_deg(p.leading_face_angle_rad)), "deg");
      line("trailing face angle (from radial)", core::format_number(core::rad_to_deg(p.trailing_face_angle_rad)), "deg");
      line("bare shell between lifters (arc)", core::format_number(p.gap_at_shell_m * 1e3), "mm");
      line("  as a chord", core::format_number(p.gap_chord_at_shell_m * 1e3), "mm");
      if (only.density_kg_m3 > 0) {
        line("mass of one lifter", core::format_number(p.mass_per_lifter_kg), "kg");
        line("mass of all lifters", core::format_number(p.total_lifter_mass_kg), "kg");
        line("lifter mass per metre of mill", core::format_number(p.mass_per_length_kg_m), "kg/m");
      }
    }
    line("open cross-section", core::format_number(p.open_area_m2 * 1e6), "mm2");
    line("open volume", core::format_number(p.open_volume_m3 * 1e3), "litre");
  }
  std::cout << os.str();
  if (!ok) {
    if (!o.stl_path.empty()) std::cerr << "liftopt: no STL written: the layout is invalid\n";
    if (!o.picture_path.empty()) std::cerr << "liftopt: no picture written: the layout is invalid\n";
    return 2;
  }
  if (!o.picture_path.empty()) {
    const std::string title = "Lifter layout, " + std::filesystem::path(config.path).filename().string() +
                              (o.overrides.empty() ? "" : " (with --set)");
    write_layout_picture(o.picture_path, mill, geometry::mill_properties(mill), title);
    std::cout << "  wrote " << o.picture_path << "\n";
  }
  if (!o.stl_path.empty()) {
    geometry::MeshOptions mo;
    mo.chord_tolerance_m = o.chord_tolerance_m;
    const geometry::TriangleMesh mesh = geometry::mill_mesh(mill, mo);
    const geometry::MeshCheck check = geometry::check_mesh(mesh);
    if (!check.watertight())
      throw core::RunError("the mill mesh is not watertight (" + std::to_string(check.boundary_edges) + " open, " +
                           std::to_string(check.non_manifold_edges) + " non-manifold, " +
                           std::to_string(check.misoriented_edges) + " misoriented edges); please report this layout");
    try {
      geometry::write_stl(o.stl_path, mesh, o.stl_ascii);
    } catch (const core::RunError& e) {
      throw core::InputError(std::string("--stl: ") + e.what());  // a failed write is the user's to fix (disk, rights)
    }
    std::cout << "  wrote " << o.stl_path << ": " << mesh.triangles.size() << " triangles, watertight, enclosing "
              << core::format_number(geometry::enclosed_volume_m3(mesh) * 1e3) << " litre (chord tolerance "
              << core::format_number(o.chord_tolerance_m * 1e3) << " mm)\n";
  }
  return 0;
}

}  // namespace liftopt::app
