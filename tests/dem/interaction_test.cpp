// The interaction table: a pair's row replaces the mixing rule (the smaller of the two materials' values) for that
// pair only. Head-on impacts of two equal glass-like spheres of different materials against the closed forms of
// impact_test.cpp (linear model: the rebound ratio is exactly the pair's restitution, the half-period
// pi / sqrt(k/m* - (c/2m*)^2) with k the pair's stiffness).
#include <gtest/gtest.h>

#include <cmath>

#include "dem/interaction.hpp"
#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {
using testing::glass;
using testing::rest_settings;

constexpr double r = 0.005, v0 = 0.5;

/// Materials a (e 0.9), b (e 0.8) and c (e 0.7); a sphere of material `left` and one of `right` approach at +-v0.
Scene pair_impact(int left, int right) {
  Scene s;
  Material a = glass(0.9, 0.0), b = glass(0.8, 0.0), c = glass(0.7, 0.0);
  a.name = "a", b.name = "b", c.name = "c";
  s.materials = {a, b, c};
  s.contact = Linear{};
  s.gravity_m_s2 = core::Vec3::Zero();
  s.particles.push_back(Particle{r, left, core::Vec3(-r - 1e-5, 0, 0), core::Vec3(v0, 0, 0), core::Vec3::Zero()});
  s.particles.push_back(Particle{r, right, core::Vec3(r + 1e-5, 0, 0), core::Vec3(-v0, 0, 0), core::Vec3::Zero()});
  return s;
}

/// Contact time of the linear model for m* = m/2, stiffness k and restitution e.
double contact_time(double k, double e) {
  const double ms = testing::sphere_mass(2500, r) / 2, l = std::log(e);
  const double c = 2 * std::sqrt(ms * k) * (-l) / std::sqrt(l * l + M_PI * M_PI);
  return M_PI / std::sqrt(k / ms - std::pow(c / (2 * ms), 2));
}

/// The rebound ratio and the contact time of one impact.
std::pair<double, double> impact(const Scene& scene, double tc) {
  const RunRecord run = simulate(scene, rest_settings(3 * tc, tc / 2000), 1);
  EXPECT_EQ(run.collisions.size(), 1u);
  const double duration = run.collisions.empty() ? 0 : run.collisions[0].duration_s;
  return {run.final_particles[1].velocity_m_s.x() / v0, duration};
}

TEST(Interaction, ARowsRestitutionAndStiffnessReplaceTheMixingRule) {
  Scene s = pair_impact(0, 1);
  Interaction row;
  row.material_a = 1, row.material_b = 0;  // given as b/a: the order does not matter
  row.restitution = 0.3;
  row.kn_N_m = 2e5;
  s.interactions.push_back(row);
  const double tc = contact_time(2e5, 0.3);
  const auto [ratio, duration] = impact(s, tc);
  EXPECT_NEAR(ratio, 0.3, 0.005 * 0.3);  // the row's, not min(0.9, 0.8) = 0.8
  EXPECT_NEAR(duration, tc, 0.002 * tc);  // kn 2e5 N/m as given, not 1e5 x 1e5 / 2e5 = 5e4 N/m in series
  const PairProperties p = pair_properties(s, 0, 1);
  EXPECT_TRUE(p.restitution_from_table && p.kn_from_table);
  EXPECT_FALSE(p.friction_from_table || p.ks_from_table || p.rolling_friction_from_table);
  EXPECT_EQ(p.restitution, 0.3);
  EXPECT_EQ(p.kn_N_m, 2e5);
  EXPECT_EQ(p.ks_N_m, 5e4);
}

TEST(Interaction, APairWithoutARowKeepsTheSmallerOfTheTwoValues) {
  Scene s = pair_impact(0, 2);  // a/c, while the table has a row for a/b only
  Interaction row;
  row.material_a = 0, row.material_b = 1;
  row.restitution = 0.3;
  row.friction = 0.9;
  s.interactions.push_back(row);
  const double tc = contact_time(5e4, 0.7);
  const auto [ratio, duration] = impact(s, tc);
  EXPECT_NEAR(ratio, 0.7, 0.005 * 0.7);  // min(0.9, 0.7)
  EXPECT_NEAR(duration, tc, 0.002 * tc);
  const PairProperties p = pair_properties(s, 2, 0);
  EXPECT_FALSE(p.restitution_from_table || p.friction_from_table);
  EXPECT_EQ(p.restitution, 0.7);
  EXPECT_EQ(p.friction, 0.0);
  EXPECT_EQ(pair_properties(s, 1, 0).friction, 0.9);
}

// Hertz-Mindlin: seed 003's damping recovers the pair's restitution within 3 % (impact_test.cpp), so a row's 0.3
// is told from the rule's min(0.9, 0.8) = 0.8; E* and G* stay the two materials'.
TEST(Interaction, HertzMindlinTakesTheRowsRestitution) {
  Scene s = pair_impact(0, 1);
  s.contact = HertzMindlin{};
  Interaction row;
  row.material_a = 0, row.material_b = 1;
  row.restitution = 0.3;
  s.interactions.push_back(row);
  const RunRecord run = simulate(s, rest_settings(2e-3, 1e-7), 1);
  EXPECT_NEAR(run.final_particles[1].velocity_m_s.x() / v0, 0.3, 0.03 * 0.3);
  s.interactions.clear();
  const RunRecord rule = simulate(s, rest_settings(2e-3, 1e-7), 1);
  EXPECT_NEAR(rule.final_particles[1].velocity_m_s.x() / v0, 0.8, 0.03 * 0.8);
}

TEST(Interaction, APairGivenTwiceOrAnUnknownMaterialIsAProblemOfTheScene) {
  Scene s = pair_impact(0, 1);
  Interaction ab, ba, bad;
  ab.material_a = 0, ab.material_b = 1, ba.material_a = 1, ba.material_b = 0, bad.material_a = 0, bad.material_b = 7;
  s.interactions = {ab, ba, bad};
  const std::vector<std::string> problems = s.problems();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "interactions[1]: the material pair is also interactions[0]");
  EXPECT_EQ(problems[1], "interactions[2]: material index out of range");
}

}  // namespace
}  // namespace liftopt::dem
