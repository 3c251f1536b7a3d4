#pragma once
#include "core/frame.hpp"
#include "geometry/profiles/profile.hpp"

namespace liftopt::geometry {

/// One corner of a drawn lifter section and the edge from it to the next corner.
struct PolylineVertex {
  core::Vec2 p = core::Vec2::Zero();  ///< (u, v) in the lifter frame, m
  /// DXF bulge of the edge to the next vertex: tan(included angle / 4), > 0 an arc turning counter-clockwise from
  /// this vertex to the next, < 0 clockwise, 0 a straight edge. |bulge| = 1 is a half circle.
  double bulge = 0;
  bool operator==(const PolylineVertex&) const = default;
};

/// A lifter section drawn by the engineer: a closed polyline of straight edges and circular arcs (DXF bulges) in
/// the lifter frame (core/frame.hpp: u = x along the shell, leading face towards +u; v = y radially inward, the
/// shell's tangent line under the lifter's centre line at v = 0). The vertices are kept as drawn, in either
/// orientation; outline() turns them counter-clockwise. Asymmetric and concave sections are allowed; arcs must
/// bulge out of the bar (a concave arc is refused: outline arcs are convex, counter-clockwise about their centre).
///
/// Sitting on the shell: the lowest point of the section (vertices and arcs) must be at v <= 0, i.e. on or below
/// the tangent line, where the shell steel is (the shell rises to v = R - sqrt(R^2 - u^2) >= 0 beside the centre
/// line), so the bar always meets the shell; validity's `lifter_exposed_in_pieces` then checks, for the actual
/// radius, that it rises above the shell in one piece.
///
/// Heights and widths: total_height_m() is the highest v (above the base line v = 0), base_width_m() the section's
/// whole extent along u (max u - min u). The section is placed where it was drawn relative to the centre line
/// u = 0 (an asymmetric bar need not be centred).
///
/// Face angles, for any outline: the leading face runs from the leading base corner, the point of largest u on the
/// section's lowest level, to the leading top, the point of largest u on its highest level; the trailing face
/// likewise with the smallest u. Each angle is that chord's angle from the radial direction, > 0 leaning towards
/// the centre line (profile.hpp's definition; for a trapezoid, triangle, semicircle or roof it gives their own).
struct Polyline {
  static constexpr std::string_view name = "polyline";
  static constexpr std::string_view description =
      "a section drawn by the engineer: a closed polyline of straight edges and arcs (DXF bulges), from "
      "lifters.outline_mm or lifters.outline_file (CSV or DXF)";
  /// Largest number of vertices (the wall query handles at most 256 exposed faces).
  static constexpr std::size_t max_vertices = 250;
  /// Largest |bulge|: a half circle per edge.
  static constexpr double max_abs_bulge = 1.0;

  std::vector<PolylineVertex> vertices;

  /// An asymmetric lab-mill bar, centred on its base: 24 mm base, 14 mm high, a 25 degree leading face, a nearly radial trailing side
  /// and a rounded trailing top corner (polyline.cpp gives the numbers).
  static Polyline example();
  std::vector<std::string> problems() const;
  Outline outline() const;
  double total_height_m() const;
  double base_width_m() const;
  double area_m2() const;
  FaceAngles face_angles() const;
  /// vertex_count, then vertex_NNN_x_m, vertex_NNN_y_m, vertex_NNN_bulge for each vertex as drawn.
  std::vector<ProfileDimension> dimensions() const;

  /// Signed area of the section as drawn (arcs exact), m^2: > 0 counter-clockwise, < 0 clockwise.
  double signed_area_m2() const;
  /// True when the vertices run clockwise (outline() reverses them).
  bool clockwise() const { return signed_area_m2() < 0; }
  bool operator==(const Polyline&) const = default;
};

/// The problem of a closed point list with arcs flattened into chords: the two edges (vertex indices of their
/// starts) that cross or touch, or {-1, -1} when the polygon is simple. CGAL's exact predicates, in validity.cpp.
/// `edge_of[i]` is the polyline edge chord i belongs to.
std::pair<int, int> first_self_intersection(const std::vector<core::Vec2>& pts, const std::vector<int>& edge_of);

}  // namespace liftopt::geometry
