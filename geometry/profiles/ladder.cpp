#include "geometry/profiles/ladder.hpp"

#include <cmath>

#include "geometry/profiles/common.hpp"

namespace liftopt::geometry {
using namespace profile_detail;

std::vector<std::string> Ladder::problems() const {
  std::vector<std::string> p = height_width_problems(name, height_m, width_m);
  // More than 100 steps is a saw blade, not a liner; it would also make every wall query slow.
  if (step_count < 1 || step_count > 100)
    p.push_back(std::string(name) + ".step_count = " + std::to_string(step_count) +
                " is out of range (allowed: an integer from 1 to 100)");
  return p;
}

Outline Ladder::outline() const {
  // Step k (1..n) spans u in [x_{k-1}, x_k] with its top at k h / n: full height at the leading (+u) face.
  const int n = step_count < 1 ? 1 : step_count;
  const double a = width_m / 2, dx = width_m / n, dy = height_m / n;
  Outline o;
  o.edges.push_back({{-a, 0}, std::nullopt});
  o.edges.push_back({{a, 0}, std::nullopt});
  o.edges.push_back({{a, height_m}, std::nullopt});
  for (int k = n; k >= 2; --k) {
    const double x = -a + (k - 1) * dx;
    o.edges.push_back({{x, k * dy}, std::nullopt});
    o.edges.push_back({{x, (k - 1) * dy}, std::nullopt});
  }
  o.edges.push_back({{-a, dy}, std::nullopt});
  return o;
}

// Steps of width w/n and heights h/n, 2h/n, ..., h: w h (n + 1) / (2 n).
double Ladder::area_m2() const {
  const int n = step_count < 1 ? 1 : step_count;
  return width_m * height_m * (n + 1) / (2.0 * n);
}

// The leading face is vertical; the trailing side's chord runs from (-w/2, 0) to the top step's trailing corner
// (w/2 - w/n, h).
FaceAngles Ladder::face_angles() const {
  const int n = step_count < 1 ? 1 : step_count;
  return {0, std::atan2(width_m * (n - 1) / n, height_m)};
}

std::vector<ProfileDimension> Ladder::dimensions() const {
  return {{"height_m", height_m}, {"width_m", width_m}, {"step_count", static_cast<double>(step_count), true}};
}

}  // namespace liftopt::geometry
