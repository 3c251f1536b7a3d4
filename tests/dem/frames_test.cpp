// Picture frames (Settings::final_revolution_frames): evenly spaced over the last revolution of the window, the
// last at its end, and without any effect on what the run measures.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {

Settings frames_run(int frames) {
  Settings st;
  st.threads = 1;
  st.spinup_revolutions = 0;
  st.measured_revolutions = 1.2;  // longer than one revolution: the frames must skip the first 0.2
  st.samples_per_revolution = 20;
  st.snapshot_every_samples = 2;
  st.final_revolution_frames = frames;
  return st;
}

// small_mill at 0.75 Nc turns at 0.75 x 42.3 / sqrt(0.14) rpm = 84.8 rpm, a period of 0.708 s. Four frames over
// the last of 1.2 revolutions fall at 0.45, 0.7, 0.95 and 1.2 revolutions into the window, i.e. the mill angle
// advances a quarter turn from frame to frame, to within a time step (about 1e-5 of a revolution here).
TEST(Frames, EvenlySpacedOverTheLastRevolutionAndMeasurementsUnchanged) {
  const Scene s = testing::small_mill(40, 4, 0.75);
  const RunRecord with = simulate(s, frames_run(4), 3), without = simulate(s, frames_run(0), 3);
  ASSERT_EQ(with.frames.size(), 4u);
  EXPECT_TRUE(without.frames.empty());
  const double period = 2 * M_PI / with.mill_speed_rad_s, step = with.timestep_s;
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(with.frames[k].time_s, period * (0.2 + 0.25 * (k + 1)), 2 * step) << k;
    EXPECT_NEAR(with.frames[k].mill_angle_rad, with.mill_speed_rad_s * with.frames[k].time_s, 1e-9) << k;  // no spin-up here
    EXPECT_EQ(with.frames[k].particles.size(), 40u);
  }
  EXPECT_NEAR(with.frames.back().time_s, with.measured_time_s, 0.5 * step);
  // The frames are extra: the analysed snapshots and every figure are bit-identical to a run without them.
  ASSERT_EQ(with.snapshots.size(), without.snapshots.size());
  for (std::size_t k = 0; k < with.snapshots.size(); ++k) EXPECT_EQ(with.snapshots[k].time_s, without.snapshots[k].time_s);
  EXPECT_EQ(with.net_power_W.mean, without.net_power_W.mean);
  EXPECT_EQ(with.kinetic_energy_J.mean, without.kinetic_energy_J.mean);
  EXPECT_EQ(with.final_particles[7].position_m, without.final_particles[7].position_m);
}

// A window shorter than a revolution: the frames spread over the whole window.
TEST(Frames, AWindowShorterThanARevolutionIsCoveredWhole) {
  Settings st = frames_run(2);
  st.measured_revolutions = 0.1;
  const RunRecord r = simulate(testing::small_mill(20, 4, 0.75), st, 3);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_NEAR(r.frames[0].time_s, r.measured_time_s / 2, r.timestep_s);
  EXPECT_NEAR(r.frames[1].time_s, r.measured_time_s, 0.5 * r.timestep_s);
}

TEST(Frames, NegativeCountIsASettingsProblem) {
  Settings st;
  st.final_revolution_frames = -1;
  const auto p = st.problems();
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "final_revolution_frames must be >= 0");
}

}  // namespace
}  // namespace liftopt::dem
