#pragma once
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/outline.hpp"

/// Checks and outline building shared by the profile files (not part of the geometry interface).
namespace liftopt::geometry::profile_detail {

/// x with 6 significant digits, as the problem messages print values.
std::string fmt_value(double x);

// Messages read `trapezoidal.top_width_m = 0.03 is out of range (allowed: 0 <= top_width_m <= width_m = 0.02)`,
// so the app can prefix the config key and the user sees field, value and the allowed range.
void require_positive(std::vector<std::string>& p, std::string_view profile, std::string_view field, double x);
void require_non_negative(std::vector<std::string>& p, std::string_view profile, std::string_view field, double x);

/// Height and base width, the two lengths every polygonal profile has.
std::vector<std::string> height_width_problems(std::string_view profile, double height_m, double width_m);

/// Polygon outline from CCW vertices, dropping repeated vertices (a zero top width or tilted height collapses one).
Outline polygon(std::initializer_list<core::Vec2> pts);

}  // namespace liftopt::geometry::profile_detail
