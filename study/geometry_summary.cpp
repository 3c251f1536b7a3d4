#include "study/geometry_summary.hpp"

#include <cmath>

#include "core/units.hpp"
#include "geometry/properties.hpp"
#include "geometry/validity.hpp"

namespace liftopt::study {
namespace {

using json = nlohmann::ordered_json;

/// A figure, or null where geometry prints none (no density, or not this kind of layout).
json figure(bool shown, double x) { return shown && std::isfinite(x) ? json(x) : json(nullptr); }

}  // namespace

json geometry_summary(const MillSpec& config) {
  const geometry::MillGeometry mill = config.mill_geometry();
  const geometry::Verdict verdict = geometry::check_validity(mill, config.validity_limits());
  const bool valid = verdict.valid();
  const bool lifters = mill.lifter_count() > 0;
  const bool single = lifters && !config.lifter_rows_given;
  // geometry prints the figures of a valid layout only (an invalid one may have overlapping, unmeasurable lifters)
  geometry::MillProperties p;
  if (valid) p = geometry::mill_properties(mill);

  json j;
  j["config"] = config.path;
  j["mill_diameter_mm"] = mill.diameter_m * 1e3;
  j["mill_length_mm"] = mill.length_m * 1e3;
  j["periodic_axial"] = mill.periodic_axial;
  j["lifter_count"] = mill.lifter_count();
  j["valid"] = valid;
  json findings = json::array();
  for (const geometry::Finding& f : verdict.findings)
    findings.push_back({{"severity", f.severity == geometry::Severity::error ? "error" : "warning"}, {"rule", f.rule}, {"message", f.message}});
  j["findings"] = findings;

  json rows = json::array();
  std::size_t with_lifters = 0;  // index into p.rows, which holds the rows with lifters only
  for (std::size_t i = 0; i < mill.lifter_rows.size(); ++i) {
    const geometry::LifterLayout& L = mill.lifter_rows[i];
    if (L.count == 0) continue;
    json row;
    row["name"] = L.shown_name();
    row["count"] = L.count;
    row["profile"] = config.lifter_rows[i].profile;
    row["helical"] = L.is_helical();
    row["helical_pitch_m"] = figure(L.is_helical(), L.helical_pitch_m);
    row["first_lifter_angle_deg"] = core::rad_to_deg(L.first_lifter_angle_rad);
    const bool has = valid && with_lifters < p.rows.size();
    const geometry::LifterRowProperties r = has ? p.rows[with_lifters] : geometry::LifterRowProperties{};
    ++with_lifters;
    row["lifter_height_mm"] = figure(has, r.lifter_height_m * 1e3);
    row["lifter_base_width_mm"] = figure(has, r.lifter_width_m * 1e3);
    row["profile_area_mm2"] = figure(has, r.profile_area_m2 * 1e6);
    row["exposed_area_mm2"] = figure(has, r.exposed_area_m2 * 1e6);
    row["leading_face_angle_deg"] = figure(has, core::rad_to_deg(r.leading_face_angle_rad));
    row["trailing_face_angle_deg"] = figure(has, core::rad_to_deg(r.trailing_face_angle_rad));
    row["mass_per_lifter_kg"] = figure(has && L.density_kg_m3 > 0, r.mass_per_lifter_kg);
    rows.push_back(row);
  }
  j["lifter_rows"] = rows;

  const bool one = valid && single;
  const bool one_mass = one && mill.lifter_rows.front().density_kg_m3 > 0;
  j["lifter_height_mm"] = figure(one, p.lifter_height_m * 1e3);
  j["lifter_base_width_mm"] = figure(one, p.lifter_width_m * 1e3);
  j["profile_area_mm2"] = figure(one, p.profile_area_m2 * 1e6);
  j["exposed_area_mm2"] = figure(one, p.exposed_area_m2 * 1e6);
  j["leading_face_angle_deg"] = figure(one, core::rad_to_deg(p.leading_face_angle_rad));
  j["trailing_face_angle_deg"] = figure(one, core::rad_to_deg(p.trailing_face_angle_rad));
  j["mass_per_lifter_kg"] = figure(one_mass, p.mass_per_lifter_kg);
  // the liner's totals (seed 002's lifter area ratio over every row) and its narrowest bare shell
  const bool liner = valid && lifters;
  j["lifter_area_ratio_percent"] = figure(liner, 100 * p.lifter_area_ratio);
  j["gap_at_shell_mm"] = figure(liner, p.gap_at_shell_m * 1e3);
  j["gap_chord_at_shell_mm"] = figure(liner, p.gap_chord_at_shell_m * 1e3);
  json between = nullptr;
  if (liner && config.lifter_rows_given && p.gap_row_before >= 0)
    between = {mill.lifter_rows[p.gap_row_before].shown_name(), mill.lifter_rows[p.gap_row_after].shown_name()};
  j["gap_between_rows"] = between;
  const bool masses = liner && (single ? one_mass : p.total_lifter_mass_kg > 0);
  j["total_lifter_mass_kg"] = figure(masses, p.total_lifter_mass_kg);
  j["lifter_mass_per_length_kg_m"] = figure(masses, p.mass_per_length_kg_m);
  j["open_area_mm2"] = figure(valid, p.open_area_m2 * 1e6);
  j["open_volume_litre"] = figure(valid, p.open_volume_m3 * 1e3);
  return j;
}

}  // namespace liftopt::study
