#pragma once
#include <vector>

#include "core/frame.hpp"
#include "geometry/outline.hpp"

/// The part of a lifter outline that stands above the shell, in the lifter's local frame. The shell is the circle
/// of radius R centred at (0, R) (the mill axis seen from the lifter), so a point is exposed when it lies inside
/// that disc. Shared by the wall query, the area properties and the mesh.
namespace liftopt::geometry {

/// The exposed part of one outline edge: a sub-segment or a sub-arc inside the shell disc.
struct ExposedPiece {
  bool is_arc = false;
  int edge = 0;             ///< index of the outline edge it comes from
  core::Vec2 start = core::Vec2::Zero(), end = core::Vec2::Zero();  ///< exposed end points, in outline (CCW) order
  bool starts_on_shell = false;  ///< the piece begins where the edge enters the shell disc (a re-entrant corner)
  bool ends_on_shell = false;    ///< the piece ends where the edge leaves the shell disc
  // Segment: points origin + t dir, t in [t0, t1] (m along the edge); outward normal = right of dir.
  core::Vec2 origin = core::Vec2::Zero(), dir = core::Vec2::Zero(), normal = core::Vec2::Zero();
  double t0 = 0, t1 = 0;
  // Arc: centre + radius (cos a, sin a), a in [a0, a1] (rad, CCW, a0 < a1).
  core::Vec2 center = core::Vec2::Zero();
  double radius = 0, a0 = 0, a1 = 0;
};

/// An outline vertex that lies strictly inside the shell disc.
struct ExposedVertex {
  core::Vec2 p = core::Vec2::Zero();
  core::Vec2 t_in = core::Vec2::Zero(), t_out = core::Vec2::Zero();  ///< unit tangents of the incoming and outgoing edges at the vertex
  bool convex = false;     ///< a left turn of the CCW outline (a corner a ball can touch)
};

/// Everything of one outline above the shell of radius R.
struct ExposedBoundary {
  std::vector<ExposedPiece> pieces;    ///< in outline order, starting with the piece after the outline's start
  std::vector<ExposedVertex> vertices;
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;  ///< bounding box of the pieces (all zero when none)
  int chain_count = 0;  ///< connected exposed chains (1 for every sensible lifter; 0 when fully buried)
};

/// Clip an outline against the shell disc of radius shell_radius_m (centre (0, R) in local coordinates).
ExposedBoundary exposed_boundary(const Outline& outline, double shell_radius_m);

/// Crossing-number point-in-outline test (segments and CCW arcs); boundary points are either side.
bool outline_contains(const Outline& outline, const core::Vec2& q);

/// Exact area of outline ∩ disc(centre, radius): the lifter's cross-section above the shell when centre = (0, R).
double outline_disc_intersection_area_m2(const Outline& outline, const core::Vec2& center, double radius_m);

}  // namespace liftopt::geometry
