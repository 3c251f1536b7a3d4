// Collision records by material pair: a small mill charged with balls of two materials (and a shell and lifters
// of a third) splits its collision-energy histogram by material pair; in every bin the pairs sum to the pair
// kinds, every logged collision carries the pair it was between, the objectives' per-pair spectra sum to the
// whole spectrum, and the split is the same bit for bit on 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "dem/simulate.hpp"
#include "objectives/mill_objectives.hpp"
#include "test_mills.hpp"

namespace liftopt {
namespace {

dem::Scene two_material_mill() {
  dem::Scene s = testing::small_glass_mill(0.75, 4, 0);
  dem::Material ore = testing::glass(0.6);
  ore.name = "ore";
  ore.density_kg_m3 = 2700;
  s.materials[0].name = "glass", s.materials[1].name = "liner";
  s.materials.push_back(ore);
  s.media = {{0.010, 0, 70, 0}, {0.008, 2, 70, 0}};
  return s;
}

dem::Settings short_window(int threads) {
  dem::Settings st;
  st.threads = threads;
  st.spinup_revolutions = 0.02;
  st.measured_revolutions = 0.08;
  st.particles_per_block = 20;
  return st;
}

TEST(CollisionPairs, TheMaterialPairSplitSumsToThePairKindsAndDoesNotDependOnThreads) {
  const dem::Scene s = two_material_mill();
  const dem::RunRecord run = dem::simulate(s, short_window(1), 3);
  const dem::EnergyHistogram& h = run.collision_energy;
  ASSERT_EQ(h.material_count, 3);
  std::size_t bins = 0;
  for (const auto& c : h.counts) bins = std::max(bins, c.size());
  ASSERT_GT(bins, 0u);
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < bins; ++k) {
    std::uint64_t by_kind = 0, by_pair = 0;
    for (const auto& c : h.counts) by_kind += k < c.size() ? c[k] : 0;
    for (const auto& c : h.counts_by_material_pair) by_pair += k < c.size() ? c[k] : 0;
    EXPECT_EQ(by_pair, by_kind) << "bin " << k;
    total += by_kind;
  }
  ASSERT_GT(total, 20u);
  // ball-ball between the charge's materials, walls of the liner; a <= b
  std::set<std::pair<int, int>> seen;
  for (const dem::Collision& c : run.collisions) {
    EXPECT_LE(c.material_a, c.material_b);
    if (c.kind == dem::PairKind::ball_ball) {
      EXPECT_EQ(c.material_a, std::min(run.final_particles[c.particle].material, run.final_particles[c.other].material));
      EXPECT_EQ(c.material_b, std::max(run.final_particles[c.particle].material, run.final_particles[c.other].material));
    } else {
      EXPECT_TRUE(c.material_a == 1 || c.material_b == 1) << "a wall contact is with the liner";
    }
    seen.insert({c.material_a, c.material_b});
  }
  EXPECT_TRUE(seen.count({0, 2}) && seen.count({0, 0}) && seen.count({2, 2})) << "glass/ore, glass/glass and ore/ore collide";

  // the objectives: one entry per pair with collisions, named, whose spectra add up to the whole spectrum
  const objectives::MillObjectives o = objectives::compute_objectives(run, s);
  ASSERT_GE(o.collisions_by_material_pair.size(), 4u);
  std::set<std::string> names;
  for (const auto& m : o.collisions_by_material_pair) names.insert(m.pair);
  EXPECT_TRUE(names.count("glass/ore") && names.count("glass/liner") && names.count("liner/ore") && names.count("ore/ore"));
  for (std::size_t k = 0; k < o.collision_spectrum.size(); ++k) {
    double sum = 0;
    for (const auto& m : o.collisions_by_material_pair) sum += m.spectrum[k].collisions_per_s;
    EXPECT_NEAR(sum, o.collision_spectrum[k].collisions_per_s, 1e-9 * (1 + o.collision_spectrum[k].collisions_per_s)) << k;
  }
  for (const auto& m : o.collisions_by_material_pair) {
    EXPECT_GT(m.collisions_per_s, 0) << m.pair;
    EXPECT_TRUE(std::isfinite(m.milling_rate_J_per_contact.mean)) << m.pair;
  }

  // the same split on two threads, bit for bit
  const dem::RunRecord two = dem::simulate(s, short_window(2), 3);
  EXPECT_EQ(two.collision_energy.counts_by_material_pair, h.counts_by_material_pair);
  ASSERT_EQ(two.collisions.size(), run.collisions.size());
  for (std::size_t c = 0; c < run.collisions.size(); ++c) {
    EXPECT_EQ(two.collisions[c].material_a, run.collisions[c].material_a);
    EXPECT_EQ(two.collisions[c].material_b, run.collisions[c].material_b);
  }
}

}  // namespace
}  // namespace liftopt
