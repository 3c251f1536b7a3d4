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

/// An arc edge as a circle and an angle range: counter-clockwise about `center` from `a0` to `a1` (radians,
/// a0 < a1 <= a0 + 2 pi).
struct ArcSpan {
  core::Vec2 center;
  double radius = 0, a0 = 0, a1 = 0;
};

/// The span of edge `i` of `o`, which must be an arc, from its start to the next edge's start.
ArcSpan arc_span(const Outline& o, std::size_t i);

/// Area enclosed by a CCW outline (Green's theorem, arcs exact), m^2; equals profile_area_m2 for profile outlines.
double outline_area_m2(const Outline& o);

/// Centroid of the region a CCW outline encloses (Green's theorem, arcs exact), m; the whole section, including
/// the part buried in the shell.
core::Vec2 outline_centroid_m(const Outline& o);

}  // namespace liftopt::geometry
