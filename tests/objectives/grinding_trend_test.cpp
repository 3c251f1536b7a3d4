// The grinding model on short DEM runs of a small mill (150 x 50 mm, 8 rectangular 8 x 10 mm lifters, 200 glass
// balls of 10 mm; tests/objectives/test_mills.hpp) at 50 %, 85 % and 150 % of critical: a centrifuging mill
// grinds far less, and the per-batch spectra add up to the window's.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/units.hpp"
#include "dem/simulate.hpp"
#include "objectives/grinding/grinding.hpp"
#include "test_mills.hpp"

namespace {

using namespace liftopt;
namespace gr = objectives::grinding;

struct Outcome {
  dem::RunRecord run;
  gr::GrindingFigures g;
};

const Outcome& speed_run(double fraction) {
  static std::map<double, Outcome> cache;
  auto it = cache.find(fraction);
  if (it != cache.end()) return it->second;
  const dem::Scene scene = liftopt::testing::small_glass_mill(fraction, 8, 200);
  dem::Settings s;
  // above critical the ring needs a few revolutions to turn rigidly (tests/objectives/trend_test.cpp)
  s.spinup_revolutions = fraction > 1 ? 6 : 1;
  s.measured_revolutions = 2;
  s.threads = 1;
  Outcome out;
  out.run = dem::simulate(scene, s, /*seed=*/7);
  gr::Ore ore;
  gr::CaptureSetup setup;
  setup.ball_radius_m = 0.005;
  // the ore that fills the ball bed's voids (U = 1): 0.4 x 200 balls' volume x 2700 kg/m^3 (study/ore.hpp)
  setup.ore_mass_kg = 0.4 * 200 * core::pi * 1e-6 / 6 * ore.density_kg_m3;
  out.g = gr::grinding_figures(ore, setup, out.run);
  return cache.emplace(fraction, std::move(out)).first->second;
}

double coarse_S(const Outcome& o) { return o.g.window.kinetics.S_per_s[0]; }

}  // namespace

// ctest runs every TEST in a process of its own, so the assertions on one set of runs share one TEST.
//
// What the capture model gives here: this mill's collisions are weak (10 mm glass balls: Ecs ~ 1e-4 kWh/t on the
// captured bed), where t10 = A (1 - exp(-b Ecs)) is linear, so S_i follows the collision power per ore mass (a
// Herbst-Fuerstenau rate). It does not rise from 50 % to 85 % of critical in this small mill (measured: 0.0041 and
// 0.0037 1/s), so the test asserts what the model guarantees: a centrifuging ring grinds far less, and each
// collision is in one batch.
TEST(GrindingTrend, ACentrifugingMillGrindsFarLessAndTheBatchesSplitTheWindow) {
  const Outcome& slow = speed_run(0.5);
  const Outcome& fast = speed_run(0.85);
  const Outcome& ring = speed_run(1.5);
  EXPECT_GT(coarse_S(slow), 0);
  EXPECT_GT(coarse_S(fast), 0);
  // a ring turning with the shell has few and weak collisions
  EXPECT_LT(coarse_S(ring), 0.3 * coarse_S(slow)) << coarse_S(ring) << " vs " << coarse_S(slow) << " 1/s";
  EXPECT_LT(coarse_S(ring), 0.3 * coarse_S(fast)) << coarse_S(ring) << " vs " << coarse_S(fast) << " 1/s";
  EXPECT_LT(ring.g.grinding_rate_t_h.mean, 0.3 * fast.g.grinding_rate_t_h.mean);
  EXPECT_TRUE(std::isfinite(fast.g.specific_energy_kWh_t.mean));
  // two whole-revolution batches, each with its own spectra and a finite spread
  ASSERT_EQ(fast.g.S_per_s_by_batch.size(), 2u);
  EXPECT_TRUE(std::isfinite(fast.g.grinding_rate_t_h.stderr_));
  // every finished collision of the window is in exactly one batch (two whole revolutions: no remainder)
  for (int q = 0; q < dem::pair_kind_count; ++q) {
    const auto& whole = fast.run.collision_energy.counts[static_cast<std::size_t>(q)];
    std::vector<std::uint64_t> sum(whole.size(), 0);
    for (const auto& b : fast.run.collision_energy_by_batch) {
      const auto& c = b.counts[static_cast<std::size_t>(q)];
      ASSERT_LE(c.size(), whole.size());
      for (std::size_t k = 0; k < c.size(); ++k) sum[k] += c[k];
    }
    EXPECT_EQ(sum, whole) << dem::pair_kind_names[static_cast<std::size_t>(q)];
  }
  // the PBM's cost (three grinds: the window and two batches): 14-45 ms measured on a loaded 2-core machine, against
  // 3-9 s for these 200-ball runs and 30 s or more for a lab-mill evaluation; 0.25 s would still be under 1 % of one
  EXPECT_LT(fast.g.pbm_wall_s, 0.25) << fast.g.pbm_wall_s << " s vs " << fast.run.wall_seconds << " s";
  for (const Outcome* o : {&slow, &fast, &ring})
    std::printf("grinding trend: S_top %.4g 1/s, grinding rate %.4g t/h, net power %.4g W, dissipation %.4g W; PBM %.3g ms, DEM %.3g s\n",
                coarse_S(*o), o->g.grinding_rate_t_h.mean, o->run.net_power_W.mean, o->run.dissipation_W.mean, o->g.pbm_wall_s * 1e3,
                o->run.wall_seconds);
}
