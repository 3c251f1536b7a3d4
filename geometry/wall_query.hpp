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
  int index = 0;          ///< lifter number for lifters; 0 (z = 0) or 1 (z = L) for lids; 0 for the shell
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
/// rotating frame. Built once per design; each query is O(1) in the lifter count (only the two lifters that
/// bracket the point's angle are examined) and allocates nothing.
///
/// Features are reported Voronoi-style so a sphere gets one contact per touched face: the interior of a face
/// (segment or arc) when the foot of the perpendicular falls inside it, or a convex edge/vertex otherwise.
/// Re-entrant corners (a lifter face meeting the shell, a concave step of a ladder) therefore give one contact
/// on each side, and convex edges give exactly one.
class WallQuery {
 public:
  explicit WallQuery(const MillGeometry& mill);

  /// Every wall feature whose surface lies within range_m of p (gap_m < range_m), mill frame.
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
