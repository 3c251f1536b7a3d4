#include "study/spec.hpp"

#include <algorithm>
#include <cmath>

#include "core/units.hpp"
#include "objectives/objective_table.hpp"
#include "study/charge.hpp"

namespace liftopt::study {

double MillSpec::largest_ball_diameter_m() const {
  double d = 0;
  for (const auto& m : media)
    if (!m.count || *m.count > 0) d = std::max(d, m.diameter_m);  // a class left out (count 0) sets no scale
  return d;
}

double MillSpec::bulk_fill_fraction() const {
  const double mill_volume_m3 = core::pi * mill.diameter_m * mill.diameter_m / 4 * mill.length_m;
  double bulk = 0;
  for (const auto& m : media)
    if (m.classic() && !m.is_ore())
      bulk += m.count ? *m.count * core::pi / 6 * std::pow(m.diameter_m, 3) / mill_volume_m3 / (1 - bed_porosity)
                      : m.fill_fraction.value_or(0);
  if (std::all_of(media.begin(), media.end(), [](const MediaSpec& m) { return m.classic() && !m.is_ore(); })) return bulk;
  // graded classes and ore: as placed; ore fills the ball bed's voids first and adds bulk only beyond them
  double ore_bulk = 0;
  for (const ChargeSize& s : resolve_charge(*this)) {
    const MediaSpec& m = media[s.media_index];
    const double solid = s.count * core::pi / 6 * std::pow(s.diameter_m, 3) / mill_volume_m3;
    if (s.ore) ore_bulk += solid / (1 - ore_bed_porosity);
    else if (!m.classic()) bulk += solid / (1 - bed_porosity);
  }
  return bulk + std::max(0.0, ore_bulk - bed_porosity * ball_bed_filling(*this));
}

geometry::ValidityLimits MillSpec::validity_limits() const {
  geometry::ValidityLimits limits;
  limits.max_ball_diameter_m = largest_ball_diameter_m();
  limits.max_height_fraction = lifter_rows.front().max_height_fraction_of_radius;
  for (const LiftersSpec& row : lifter_rows) limits.row_max_height_fraction.push_back(row.max_height_fraction_of_radius);
  return limits;
}

std::string MillSpec::where(const std::string& key) const {
  const auto it = run.key_where.find(key);
  return it == run.key_where.end() ? path : it->second;
}

int MillSpec::lifter_count() const {
  int n = 0;
  for (const LiftersSpec& row : lifter_rows) n += std::max(0, row.count);
  return n;
}

const LiftersSpec* MillSpec::find_lifter_row(const std::string& name) const {
  for (const LiftersSpec& row : lifter_rows)
    if (row.name == name) return &row;
  return nullptr;
}

geometry::MillGeometry MillSpec::mill_geometry() const {
  geometry::MillGeometry g;
  g.diameter_m = mill.diameter_m;
  g.length_m = mill.length_m;
  g.periodic_axial = mill.periodic_axial;
  g.lifter_rows.clear();
  for (const LiftersSpec& row : lifter_rows) {
    geometry::LifterLayout l;
    l.name = row.name;
    l.count = row.count;
    l.profile = row.shape;
    l.helical_pitch_m = row.helical_pitch_m;
    l.first_lifter_angle_rad = row.first_lifter_angle_rad;
    if (auto it = materials.find(row.material); it != materials.end()) l.density_kg_m3 = it->second.density_kg_m3;
    g.lifter_rows.push_back(std::move(l));
  }
  return g;
}

const std::vector<std::pair<std::string, std::string>>& known_objectives() {
  // read off the one table of objectives, in its order (objectives/objective_table.hpp)
  static const std::vector<std::pair<std::string, std::string>> k = [] {
    std::vector<std::pair<std::string, std::string>> v;
    for (const objectives::ObjectiveInfo& o : objectives::objective_table()) v.emplace_back(o.name, o.unit);
    return v;
  }();
  return k;
}

}  // namespace liftopt::study
