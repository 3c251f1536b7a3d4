// The profile registry (geometry/profile_registry.cpp) against the LifterProfile variant: every alternative has
// exactly one row, with its own name, and every row's outline is a closed counter-clockwise boundary. The checks
// loop over the variant and the registry, so a new profile is tested here without editing this file.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "core/units.hpp"
#include "geometry/profile_registry.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;

// The vertices of an outline with each arc replaced by a 32-piece polyline, for the self-crossing check.
std::vector<core::Vec2> polyline(const Outline& o) {
  std::vector<core::Vec2> pts;
  const std::size_t n = o.edges.size();
  for (std::size_t i = 0; i < n; ++i) {
    pts.push_back(o.edges[i].start);
    if (!o.edges[i].arc_center) continue;
    const auto [c, r, a0, a1] = arc_span(o, i);
    for (int k = 1; k < 32; ++k) {
      const double t = a0 + (a1 - a0) * k / 32;
      pts.push_back(c + r * core::Vec2(std::cos(t), std::sin(t)));
    }
  }
  return pts;
}

double cross(const core::Vec2& o, const core::Vec2& a, const core::Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Proper crossing of segments pq and rs (touching at an end point does not count).
bool segments_cross(const core::Vec2& p, const core::Vec2& q, const core::Vec2& r, const core::Vec2& s) {
  return cross(p, q, r) * cross(p, q, s) < 0 && cross(r, s, p) * cross(r, s, q) < 0;
}

TEST(ProfileRegistry, ListsEveryVariantAlternativeExactlyOnceWithAUniqueName) {
  const auto rows = profile_registry();
  ASSERT_EQ(rows.size(), std::variant_size_v<LifterProfile>);
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    auto check = [&]<std::size_t K>(std::integral_constant<std::size_t, K>) {
      using P = std::variant_alternative_t<K, LifterProfile>;
      int rows_for_p = 0;
      for (const ProfileInfo& r : rows) rows_for_p += r.index == K && r.name == P::name;
      EXPECT_EQ(rows_for_p, 1) << P::name;
      const LifterProfile held{std::in_place_index<K>};
      EXPECT_EQ(profile_info(held).name, P::name);
      EXPECT_EQ(profile_name(held), P::name);
    };
    (check(std::integral_constant<std::size_t, I>{}), ...);
  }(std::make_index_sequence<std::variant_size_v<LifterProfile>>{});

  std::set<std::string_view> names;
  std::vector<std::string_view> in_order;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ProfileInfo& r = rows[i];
    EXPECT_TRUE(names.insert(r.name).second) << "repeated profile name " << r.name;
    EXPECT_FALSE(r.name.empty());
    EXPECT_FALSE(r.description.empty()) << r.name;
    EXPECT_EQ(r.index, i) << r.name;  // profile_names() promises LifterProfile order
    EXPECT_EQ(r.example().index(), r.index) << r.name;
    in_order.push_back(r.name);
  }
  EXPECT_EQ(profile_names(), in_order);
}

TEST(ProfileRegistry, EveryExampleIsValidAndItsOutlineIsClosedAndCounterClockwise) {
  for (const ProfileInfo& r : profile_registry()) {
    SCOPED_TRACE(std::string(r.name));
    const LifterProfile p = r.example();
    EXPECT_TRUE(r.problems(p).empty());
    const Outline o = r.outline(p);
    const double h = r.height_m(p), w = r.width_m(p);
    ASSERT_GE(o.edges.size(), 2u);
    const std::size_t n = o.edges.size();
    std::size_t arcs = 0;
    for (std::size_t i = 0; i < n; ++i) {
      // Closed: every edge, including the last one back to the first vertex, has a length, and an arc's end is
      // on its circle.
      const core::Vec2 a = o.edges[i].start, b = o.edges[(i + 1) % n].start;
      EXPECT_GT((b - a).norm(), 1e-9 * w) << "edge " << i;
      if (o.edges[i].arc_center) {
        ++arcs;
        const core::Vec2 c = *o.edges[i].arc_center;
        EXPECT_NEAR((a - c).norm(), (b - c).norm(), 1e-15) << "arc " << i;
      }
      // Inside the lifter's box: base on v = 0 from -w/2 to +w/2, top at the profile's height.
      EXPECT_GE(a.y(), 0);
      EXPECT_LE(a.y(), h * (1 + 1e-15));
      EXPECT_LE(std::abs(a.x()), w / 2 * (1 + 1e-15));
    }
    if (arcs == 0) {
      EXPECT_GE(n, 3u);
    }
    // Simple: no two non-adjacent pieces cross, so the sign of the enclosed area is the orientation.
    const std::vector<core::Vec2> pts = polyline(o);
    const std::size_t m = pts.size();
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = i + 2; j < m; ++j) {
        if (i == 0 && j == m - 1) continue;
        EXPECT_FALSE(segments_cross(pts[i], pts[i + 1], pts[j], pts[(j + 1) % m])) << "pieces " << i << ", " << j;
      }
    // Counter-clockwise: positive area by Green's theorem, equal to the closed form.
    EXPECT_GT(outline_area_m2(o), 0);
    EXPECT_NEAR(outline_area_m2(o), r.area_m2(p), 1e-12 * r.area_m2(p));
  }
}

}  // namespace
