#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/properties.hpp"
#include "objectives/trajectory.hpp"

namespace liftopt::app {

int run_trajectory(const TrajectoryOptions& o) {
  const study::MillSpec c = load_config(o.config, o.overrides);
  for (const auto& w : c.warnings) std::cerr << "liftopt: " << w << '\n';
  core::check_output_path("--csv", o.csv_path, {".csv"});
  const geometry::MillGeometry mill = c.mill_geometry();
  const double R = mill.radius_m();
  const double d = o.ball_diameter_m > 0 ? o.ball_diameter_m : c.largest_ball_diameter_m();
  const study::MediaSpec* ball = &c.media.front();
  for (const auto& m : c.media)
    if (std::abs(m.diameter_m - d) < std::abs(ball->diameter_m - d)) ball = &m;
  double friction = o.friction;
  if (friction < 0) {
    friction = c.materials.at(ball->material).friction;
  }
  // The one-ball model has one lifter: the tallest row's (a hi-lo liner's high bars do the lifting).
  const study::LiftersSpec* lifter = nullptr;
  std::size_t lifter_row = 0;
  for (std::size_t i = 0; i < c.lifter_rows.size(); ++i)
    if (c.lifter_rows[i].count > 0 &&
        (!lifter || geometry::profile_height_m(c.lifter_rows[i].shape) > geometry::profile_height_m(lifter->shape)))
      lifter = &c.lifter_rows[i], lifter_row = i;
  if (o.friction < 0) {
    // the ball on the face: the pair's [interactions] row where there is one, as the DEM takes it, else the rule
    const std::string& face = lifter ? lifter->material : c.mill.shell_material;
    friction = std::min(friction, c.materials.at(face).friction);
    for (const study::InteractionSpec& row : c.interactions)
      if (row.friction && ((row.material_a == ball->material && row.material_b == face) ||
                           (row.material_b == ball->material && row.material_a == face)))
        friction = *row.friction;
  }
  const double h = lifter ? geometry::profile_height_m(lifter->shape) : 0.0;
  std::vector<double> angles_deg = o.face_angles_deg;
  if (angles_deg.empty()) {
    geometry::MillGeometry one = mill;
    if (lifter) one.lifter_rows = {mill.lifter_rows[lifter_row]};
    angles_deg = {lifter ? core::rad_to_deg(geometry::mill_properties(one).leading_face_angle_rad) : 0.0};
  }
  std::vector<double> speeds = o.speeds.empty() ? std::vector<double>{c.mill.speed_fraction_critical} : o.speeds;
  const double fill = c.bulk_fill_fraction();
  const auto charge = objectives::ChargeSurface::from_fill(std::min(fill, 0.6), core::deg_to_rad(o.charge_incline_deg));

  std::vector<double> angles_rad;
  for (double a : angles_deg) angles_rad.push_back(core::deg_to_rad(a));
  const auto rows = objectives::trajectory_table(R, d / 2, h, angles_rad, speeds, friction, charge);

  // Printed in [0, 360) like every angle of liftopt; the toe may pass 270 (the bottom) for a small charge.
  const double toe_deg = std::fmod(core::rad_to_deg(charge.toe_angle_rad) + 720, 360);
  const double shoulder_deg = std::fmod(core::rad_to_deg(charge.shoulder_angle_rad) + 720, 360);
  std::ostringstream os;
  os << "liftopt trajectory " << c.path << "\n  one ball of " << core::format_number(d * 1e3) << " mm on a "
     << (h > 0 ? core::format_number(h * 1e3) + " mm lifter" : std::string("smooth shell")) << " in a " << core::format_number(2 * R * 1e3)
     << " mm mill, friction " << core::format_number(friction, 3) << "; charge surface from " << core::format_number(100 * fill, 3)
     << " % bulk fill inclined " << core::format_number(o.charge_incline_deg, 3) << " deg (toe "
     << core::format_number(toe_deg, 4) << " deg, shoulder " << core::format_number(shoulder_deg, 4) << " deg)\n"
     << (toe_deg > 270 ? "  the charge spans " + core::format_number(std::fmod(shoulder_deg - toe_deg + 360, 360), 4) +
                             " deg of shell, less than twice its incline: it lies wholly on the rising side, its toe past the "
                             "bottom (270 deg)\n"
                       : std::string())
     << "  angles: counter-clockwise (the turning direction) from the 3 o'clock position, deg; the bottom is 270\n\n";
  // the speed is a fraction of the critical speed (as --speed takes it), said in its header like every unit
  os << std::left << std::setw(12) << "  face deg" << std::setw(15) << "speed of crit." << std::setw(12) << "release" << std::setw(14)
     << "from vertical" << std::setw(12) << "flight s" << std::setw(11) << "impact" << std::setw(14) << "v impact m/s"
     << "outcome\n";
  std::ostringstream csv;
  csv << "face_angle_deg,speed_fraction_critical,release_angle_deg,release_from_vertical_deg,flight_time_s,impact_angle_deg,"
         "impact_speed_m_s,outcome\n";
  for (const auto& r : rows) {
    const auto& t = r.result;
    auto deg = [](double rad) { return std::isfinite(rad) ? core::rad_to_deg(rad) : rad; };
    double impact = deg(t.impact_angle_rad);
    if (std::isfinite(impact) && impact < 0) impact += 360;
    os << "  " << std::left << std::setw(10) << core::format_number(deg(r.face_angle_rad), 3) << std::setw(15)
       << core::format_number(r.speed_fraction, 3) << std::setw(12) << core::format_number(deg(t.release_angle_rad), 4) << std::setw(14)
       << core::format_number(deg(t.release_angle_from_vertical_rad), 4) << std::setw(12) << core::format_number(t.flight_time_s, 3)
       << std::setw(11) << core::format_number(impact, 4) << std::setw(14) << core::format_number(t.impact_speed_m_s, 3)
       << objectives::outcome_name(t.outcome) << "\n";
    // 6 significant digits, as this CSV has always had them
    const auto g6 = [](double x) { return core::format_general(x, 6); };
    csv << g6(deg(r.face_angle_rad)) << ',' << g6(r.speed_fraction) << ',' << g6(deg(t.release_angle_rad)) << ','
        << g6(deg(t.release_angle_from_vertical_rad)) << ',' << g6(t.flight_time_s) << ',' << g6(impact) << ',' << g6(t.impact_speed_m_s) << ','
        << objectives::outcome_name(t.outcome) << '\n';
  }
  std::cout << os.str();
  if (!o.csv_path.empty()) core::write_file_atomically(o.csv_path, csv.str());
  return 0;
}

}  // namespace liftopt::app
