// Periodic axial boundary: pairs are found across the wrap, whatever the number of cells along z.
#include <gtest/gtest.h>

#include "dem_test_util.hpp"

using namespace liftopt::dem;
using namespace liftopt::dem::testing;

namespace {

/// Two 10 mm balls approach each other across z = 0 / z = L at 0.5 m/s each, with 2 mm between their surfaces
/// through the wrap. No gravity, no walls. They meet after 2 ms (a soft-glass Hertz contact lasts well under 1 ms)
/// and, after 5 ms, must be moving apart: ball 0 towards +z. 5 ms is too short for them to meet again the other
/// way round the period (6.75 mm at 0.9 m/s in the shortest period tested).
RunRecord collide_across_the_wrap(double period_m) {
  Scene s;
  s.materials = {glass(0.9, 0.0)};
  s.contact = HertzMindlin{};
  s.gravity_m_s2 = liftopt::core::Vec3::Zero();
  s.rolling_friction = false;
  s.periodic_length_m = period_m;
  Particle a, b;
  a.radius_m = b.radius_m = 0.005;
  a.position_m = {0, 0, 0.006};
  b.position_m = {0, 0, period_m - 0.006};
  a.velocity_m_s = {0, 0, -0.5};
  b.velocity_m_s = {0, 0, 0.5};
  s.particles = {a, b};
  Settings st = rest_settings(0.005);
  st.periodic_skin_fraction = 0.3;  // the skin the cell counts below are worked out for
  return simulate(s, st, /*seed=*/1);
}

}  // namespace

// The interaction range is 2 r + skin = 10 mm + 0.3 x 5 mm = 11.5 mm. A period of 2.5 x 11.5 mm gives two cells
// along z, the case where the wrapped neighbour cells -1 and +1 are the same cell; 1.5 x 11.5 mm is too short
// (rejected), 5 x 11.5 mm gives four cells.
TEST(Periodic, PairsAreFoundAcrossTheWrapWithTwoOrMoreCells) {
  for (double cells : {2.5, 5.0}) {
    const double period = cells * 0.0115;
    const RunRecord r = collide_across_the_wrap(period);
    ASSERT_EQ(r.final_particles.size(), 2u);
    EXPECT_GT(r.final_particles[0].velocity_m_s.z(), 0.3) << "period " << period << " m: ball 0 did not rebound";
    EXPECT_LT(r.final_particles[1].velocity_m_s.z(), -0.3) << "period " << period << " m: ball 1 did not rebound";
  }
}
