#pragma once
#include <cmath>
#include <numbers>

/// SI and radians inside liftopt; conversions happen only where input is read or output written.
namespace liftopt::core {

inline constexpr double pi = std::numbers::pi;
inline constexpr double standard_gravity_m_s2 = 9.81;

constexpr double deg_to_rad(double deg) { return deg * pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / pi; }
constexpr double rpm_to_rad_s(double rpm) { return rpm * 2.0 * pi / 60.0; }
constexpr double rad_s_to_rpm(double w) { return w * 60.0 / (2.0 * pi); }

/// Critical speed of a tumbling mill in rpm, Nc = 42.3 / sqrt(D - d) with D the mill inner diameter and d
/// the ball diameter, both in m (seed 003 eq 7 writes it without d; DESIGN.md section 3 keeps d).
inline double critical_speed_rpm(double mill_diameter_m, double ball_diameter_m) {
  return 42.3 / std::sqrt(mill_diameter_m - ball_diameter_m);
}

}  // namespace liftopt::core
