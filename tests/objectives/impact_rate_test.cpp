// The impact energy rate from a capped collision log. The log keeps the collisions that ended first; when it is
// full, the rate must come from the part of the window it covers, not spread the logged energy over the whole
// window (which on an industrial mill, whose window holds millions of collisions, read 10x low).
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "objectives/mill_objectives.hpp"

namespace {

using namespace liftopt;

// Two revolutions of 1 s; a collision of 2 J (above the 1 mJ threshold) every 10 ms: 200 W throughout.
dem::RunRecord steady_impacts(std::size_t logged) {
  dem::RunRecord run;
  run.mill_speed_rad_s = 2 * core::pi;
  run.measured_time_s = 2.0;
  for (int k = 0; k < 200 && run.collisions.size() < logged; ++k) {
    dem::Collision c;
    c.kind = dem::PairKind::ball_ball;
    c.begin_s = static_cast<float>(0.005 + 0.01 * k);
    c.duration_s = 1e-4f;
    c.dissipated_J = 2.0f;
    run.collisions.push_back(c);
  }
  run.collisions_truncated = logged < 200;
  return run;
}

TEST(ImpactRate, AFullLogGivesTheRateOfTheWindowItCovers) {
  dem::Scene scene;
  const objectives::MillObjectives all = objectives::compute_objectives(steady_impacts(200), scene);
  EXPECT_NEAR(all.impact_energy_rate_W.mean, 200.0, 1e-3);
  // the log full after 50 collisions (the first 0.5 s): still 200 W, not 50 W
  const objectives::MillObjectives capped = objectives::compute_objectives(steady_impacts(50), scene);
  EXPECT_NEAR(capped.impact_energy_rate_W.mean, 200.0, 200.0 * 0.02);
  // full after 150 (1.5 s, into the second revolution): both batches are measured over what they cover
  const objectives::MillObjectives most = objectives::compute_objectives(steady_impacts(150), scene);
  EXPECT_NEAR(most.impact_energy_rate_W.mean, 200.0, 200.0 * 0.02);
}

}  // namespace
