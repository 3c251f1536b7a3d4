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

// The split by kind and material pair at once (what the grinding model reads for ore media): over the pairs it
// sums to the split by kind, over the kinds (a wall contact's particle-first pair folded onto the sorted one) to
// the split by material pair, bin by bin; a wall contact's pair has the particle's material first (the liner is
// never first); the batches' splits sum to the window's; and it is the same bit for bit on 1 and 2 threads.
TEST(CollisionPairs, TheSplitByKindAndMaterialPairSumsToBothSplitsAndDoesNotDependOnThreads) {
  const dem::Scene s = two_material_mill();
  const dem::RunRecord run = dem::simulate(s, short_window(1), 3);
  const dem::EnergyHistogram& h = run.collision_energy;
  const int nm = 3, liner = 1;
  ASSERT_EQ(h.material_count, nm);
  const auto at = [](const std::vector<std::uint64_t>& c, std::size_t k) { return k < c.size() ? c[k] : std::uint64_t{0}; };
  std::size_t bins = 0;
  for (const auto& c : h.counts) bins = std::max(bins, c.size());
  ASSERT_GT(bins, 0u);
  std::uint64_t wall_contacts = 0;
  for (int q = 0; q < dem::pair_kind_count; ++q) {
    const auto& pairs = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)];
    ASSERT_EQ(pairs.size(), static_cast<std::size_t>(nm * nm));
    for (std::size_t k = 0; k < bins; ++k) {
      std::uint64_t sum = 0;
      for (const auto& c : pairs) sum += at(c, k);
      EXPECT_EQ(sum, at(h.counts[static_cast<std::size_t>(q)], k)) << "kind " << q << ", bin " << k;
    }
    for (int a = 0; a < nm; ++a)
      for (int b = 0; b < nm; ++b) {
        std::uint64_t n = 0;
        for (const auto x : pairs[static_cast<std::size_t>(a * nm + b)]) n += x;
        if (q == static_cast<int>(dem::PairKind::ball_ball)) {
          if (a > b) {
            EXPECT_EQ(n, 0u) << "two particles' pair is sorted";
          }
        } else {
          if (a == liner || b != liner) {
            EXPECT_EQ(n, 0u) << "kind " << q << ": a wall contact is (particle, liner), got (" << a << ", " << b << ")";
          }
          wall_contacts += n;
        }
      }
  }
  EXPECT_GT(wall_contacts, 0u);
  EXPECT_GT(h.counts_by_kind_and_material_pair[1][2 * nm + liner].size() + h.counts_by_kind_and_material_pair[2][2 * nm + liner].size(), 0u)
      << "an ore particle on the liner is (ore, liner), not sorted to (liner, ore)";
  for (int a = 0; a < nm; ++a)
    for (int b = a; b < nm; ++b)
      for (std::size_t k = 0; k < bins; ++k) {
        std::uint64_t sum = 0;
        for (int q = 0; q < dem::pair_kind_count; ++q) {
          const auto& pairs = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)];
          sum += at(pairs[static_cast<std::size_t>(a * nm + b)], k);
          if (q != static_cast<int>(dem::PairKind::ball_ball) && a != b) sum += at(pairs[static_cast<std::size_t>(b * nm + a)], k);
        }
        EXPECT_EQ(sum, at(h.counts_by_material_pair[static_cast<std::size_t>(a * nm + b)], k)) << a << "/" << b << ", bin " << k;
      }
  // the batches: each split by kind and material pair too, summing to its split by kind and, over the batches, to
  // the window's joint split
  ASSERT_FALSE(run.collision_energy_by_batch.empty());
  for (int q = 0; q < dem::pair_kind_count; ++q)
    for (std::size_t p = 0; p < static_cast<std::size_t>(nm * nm); ++p)
      for (std::size_t k = 0; k < bins; ++k) {
        std::uint64_t sum = 0;
        for (const dem::EnergyHistogram& b : run.collision_energy_by_batch) {
          ASSERT_EQ(b.material_count, nm);
          sum += at(b.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)][p], k);
        }
        EXPECT_EQ(sum, at(h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)][p], k)) << "kind " << q << ", pair " << p << ", bin " << k;
      }
  for (const dem::EnergyHistogram& b : run.collision_energy_by_batch)
    for (int q = 0; q < dem::pair_kind_count; ++q)
      for (std::size_t k = 0; k < bins; ++k) {
        std::uint64_t sum = 0;
        for (const auto& c : b.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)]) sum += at(c, k);
        EXPECT_EQ(sum, at(b.counts[static_cast<std::size_t>(q)], k));
      }

  const dem::RunRecord two = dem::simulate(s, short_window(2), 3);
  EXPECT_EQ(two.collision_energy.counts_by_kind_and_material_pair, h.counts_by_kind_and_material_pair);
  ASSERT_EQ(two.collision_energy_by_batch.size(), run.collision_energy_by_batch.size());
  for (std::size_t b = 0; b < run.collision_energy_by_batch.size(); ++b)
    EXPECT_EQ(two.collision_energy_by_batch[b].counts_by_kind_and_material_pair, run.collision_energy_by_batch[b].counts_by_kind_and_material_pair)
        << "batch " << b;
}

}  // namespace
}  // namespace liftopt
