// A design's identity and resolved config name the lifter profile and list its fields by name. Archives compare
// identities as text, so the JSON of every profile is pinned here character for character.
#include <gtest/gtest.h>

#include <limits>

#include "study/identity.hpp"

namespace {

using namespace liftopt;

std::string shape_json(const geometry::LifterProfile& p) {
  study::MillSpec c;
  c.lifter_rows[0].shape = p;
  return study::resolved_config_json(c)["lifters"]["shape"].dump();
}

TEST(Identity, LifterShapeNamesTheProfileAndListsItsFields) {
  using namespace geometry;
  EXPECT_EQ(shape_json(Rectangular{0.012, 0.01}), R"({"height_m":0.012,"profile":"rectangular","width_m":0.01})");
  EXPECT_EQ(shape_json(Trapezoidal{0.012, 0.02, 0.008}),
            R"({"height_m":0.012,"profile":"trapezoidal","top_width_m":0.008,"width_m":0.02})");
  EXPECT_EQ(shape_json(Triangular{0.012, 0.02}), R"({"height_m":0.012,"profile":"triangular","width_m":0.02})");
  // The step count is an integer in the identity, not 3.0.
  EXPECT_EQ(shape_json(Ladder{0.012, 0.02, 3}),
            R"({"height_m":0.012,"profile":"ladder","step_count":3,"width_m":0.02})");
  EXPECT_EQ(shape_json(Semicircle{0.01}), R"({"profile":"semicircle","radius_m":0.01})");
  EXPECT_EQ(shape_json(TiltedRoof{0.006, 0.004, 0.02}),
            R"({"base_height_m":0.006,"profile":"tilted_roof","tilted_height_m":0.004,"width_m":0.02})");
  EXPECT_EQ(shape_json(Rectangular{std::numeric_limits<double>::infinity(), 0.01}),
            R"({"height_m":"infinity","profile":"rectangular","width_m":0.01})");
}

}  // namespace
