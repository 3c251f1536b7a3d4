#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/frame.hpp"
#include "geometry/profiles.hpp"

namespace liftopt::geometry {

/// Which wall a contact is with.
enum class WallKind : std::uint8_t { shell, lifter, lid };

/// One wall surface feature near a point, in the mill frame.
struct WallContact {
  WallKind kind = WallKind::shell;
  int index = 0;          ///< lifter number (global over the rows, row 0's first: MillGeometry) for lifters; 0 (z = 0) or 1 (z = L) for lids; 0 for the shell
  /// Which face (0 .. faces-1) or corner (faces + k) of the lifter, stable for a given design, so two contacts
  /// of one ball with one lifter (a ladder's inner corner) can keep separate tangential histories; 0 otherwise.
  int feature = 0;
  double gap_m = 0;       ///< signed distance from the point to the surface: > 0 in the open mill, < 0 inside
  core::Vec3 normal;      ///< unit normal of the surface at point_m, pointing into the open mill (towards the query point)
  core::Vec3 point_m;     ///< closest point on the surface
};

/// At most this many wall features are reported for one point (shell + two lifters' faces + two lids fit).
inline constexpr int max_wall_contacts = 8;

/// A fixed-capacity list of wall contacts: no heap allocation per query.
struct WallContacts {
  std::array<WallContact, max_wall_contacts> items;
  int count = 0;
  const WallContact* begin() const { return items.data(); }
  const WallContact* end() const { return items.data() + count; }
};

/// Distance queries against the walls of one mill (shell, lifters straight or helical, lids), in the mill's
/// rotating frame. Built once per design; queries are const, thread-safe, allocate nothing and cost O(1) in the
/// lifter count of each row (each row of a multi-row liner is searched with its own window): only lifters whose
/// angular window (the lifter's extent widened by the range, and by the twist over one range for helical bars)
/// contains the point are examined, usually one or two per row; the window is conservative, so no lifter within
/// range is ever missed, however wide the lifters or small the radius.
///
/// Features are reported Voronoi-style so a sphere gets one contact per touched face: the interior of a face
/// (segment or arc) when the foot of the perpendicular falls inside it, or a convex corner otherwise.
/// Re-entrant corners (a lifter face meeting the shell, a concave step of a ladder or of a drawn polyline)
/// therefore give one contact on each side, and convex corners give exactly one. Nothing here assumes a convex
/// section: a face's or corner's distance is its true Euclidean distance, so the nearest reported feature is the
/// nearest point of the section for any simple outline (tests/geometry/polyline_test.cpp checks concave and arc
/// outlines against the brute force). In a concave section a face may also be reported that the point sees only
/// through the solid (the far wall of a notch); it is at least as far as the near wall plus the solid between,
/// so a ball can press on it only by overlapping the near wall by more than that thickness. Helical bars are exact: each swept feature's distance is
/// min over z' of [in-slice distance^2 + (z - z')^2] (z' clamped to the lids), found by safeguarded Newton; its
/// Voronoi test is made in the slice z' of that minimum.
///
/// Conventions: the shell contact (gap R - rho) is reported wherever the point is, also beside or under a
/// lifter (a ball centre cannot be under one); a point inside a lifter's section gets that lifter's single
/// nearest exposed feature with a negative gap (only the part above the shell counts, so a point in the buried
/// sliver at the base may get none); when more than max_wall_contacts features are in range the nearest ones
/// are kept.
class WallQuery {
 public:
  /// Precompute the tables. Throws core::InputError for a geometry it cannot represent (non-positive diameter or
  /// length, a profile with problems, a zero or NaN pitch); the full rule check is check_validity().
  explicit WallQuery(const MillGeometry& mill);

  /// Every wall feature whose surface lies within range_m of p (gap_m < range_m), mill frame; out is
  /// overwritten (out.count = 0 first).
  void query(const core::Vec3& p_m, double range_m, WallContacts& out) const;

  /// The nearest wall feature to p (smallest gap_m), whatever its distance.
  WallContact nearest(const core::Vec3& p_m) const;

  const MillGeometry& mill() const { return mill_; }

  struct Impl;  ///< opaque precomputed tables (defined in wall_query.cpp)

 private:
  MillGeometry mill_;
  // Precomputed, immutable feature tables (see wall_query.cpp); shared by copies, never touched by a query's
  // allocator.
  std::shared_ptr<const Impl> impl_;
};

}  // namespace liftopt::geometry
