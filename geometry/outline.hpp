#pragma once
#include <optional>
#include <vector>

#include "core/frame.hpp"

namespace liftopt::geometry {

/// One edge of a lifter cross-section, from `start` to the next edge's start. A straight segment, or a circular
/// arc (centre, radius, counter-clockwise about the centre) when `arc_center` is set: the semicircle profile is
/// exact, not a polygon.
struct OutlineEdge {
  core::Vec2 start;
  std::optional<core::Vec2> arc_center;  ///< set for a circular arc
};

/// A closed lifter cross-section in the lifter's local frame (u along the shell, v radially inward; see
/// core/frame.hpp), counter-clockwise. The base lies on v = 0 (the tangent line at the lifter's centre); the
/// shell curves inward from it, so the base is buried in the shell and only the faces above it are exposed.
struct Outline {
  std::vector<OutlineEdge> edges;
};

/// Area enclosed by a CCW outline (Green's theorem, arcs exact), m^2; equals profile_area_m2 for profile outlines.
double outline_area_m2(const Outline& o);

}  // namespace liftopt::geometry
