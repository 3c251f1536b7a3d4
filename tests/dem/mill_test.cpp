// Mill-scale checks: a lone ball's release from the shell, pinning above critical speed, the empty mill, the
// energy balance, helical lifters' axial push.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {
using testing::glass;

// One ball (r = 10 mm) in a plain shell (D = 0.25 m, no lifters) turning at phi of the critical speed
// omega_c = sqrt(g / (R - r)). "Carried" in the classic model means locked to the shell: a free sphere would
// roll back down (its centre obeys a pendulum equation independent of omega), so sliding AND rolling friction
// are set high (mu = mu_r = 20) to lock it. The normal force m omega^2 (R-r) - m g cos(beta) vanishes at
// cos(beta) = phi^2, beta from the upward vertical (beta = 50.2 deg for phi = 0.8). The lock gives way slightly
// before the normal force vanishes (where friction demand exceeds mu N), so the release is allowed 1 deg (measured: 50.6 deg).
// After release the ball flies on the parabola y(x) = y0 + (x-x0) vy/vx - g/2 ((x-x0)/vx)^2 of its release
// state until it lands (checked to 0.2 mm: nothing but gravity may act in flight).
Scene lone_ball(double phi) {
  Scene s;
  Material ball = glass(0.5, 100);
  ball.rolling_friction = 100;
  s.materials = {ball};
  s.contact = HertzMindlin{};
  geometry::MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.05;
  s.mill = MillWalls{m, 0, 0, 0};
  const double R = 0.125, r = 0.01, Rc = R - r, wc = std::sqrt(9.81 / Rc);
  s.mill_speed_rad_s = phi * wc;
  s.particles.push_back(Particle{r, 0, core::Vec3(0, -Rc, 0.025), core::Vec3(s.mill_speed_rad_s * Rc, 0, 0),
                                 core::Vec3(0, 0, s.mill_speed_rad_s)});
  return s;
}

TEST(Mill, LoneBallLeavesTheShellWhereCosBetaIsPhiSquared) {
  const double phi = 0.8, R = 0.125, r = 0.01, Rc = R - r, g = 9.81;
  const Scene s = lone_ball(phi);
  const double w = s.mill_speed_rad_s;
  Settings st;
  st.spinup_revolutions = 0;
  st.measured_revolutions = 0.6;
  st.samples_per_revolution = 2000;
  st.snapshot_every_samples = 1;
  st.record_time_series = false;
  const RunRecord run = simulate(s, st, 1);
  int release = -1;
  for (std::size_t k = 1; k < run.snapshots.size() && release < 0; ++k)
    if (!run.snapshots[k].particles[0].in_contact && run.snapshots[k].particles[0].y_m > 0) release = static_cast<int>(k);
  ASSERT_GE(release, 0) << "the ball never left the shell";
  const ParticleState& p = run.snapshots[release].particles[0];
  const double beta = std::atan2(p.x_m, p.y_m), beta_theory = std::acos(phi * phi);
  EXPECT_NEAR(beta * 180 / M_PI, beta_theory * 180 / M_PI, 1.0);
  // the lock gives way a little before the normal force vanishes (the Mindlin spring softens as the overlap
  // goes to zero), so the ball leaves slightly slower than the shell: within 2 % of omega (R - r)
  EXPECT_NEAR(std::hypot(p.vx_m_s, p.vy_m_s), w * Rc, 0.02 * w * Rc);
  // free flight from the release state: a parabola under g alone, to float precision of the snapshots
  const double x0 = p.x_m, y0 = p.y_m, vx = p.vx_m_s, vy = p.vy_m_s;
  int checked = 0;
  for (std::size_t k = release; k < run.snapshots.size(); ++k) {
    const ParticleState& q = run.snapshots[k].particles[0];
    if (q.in_contact) break;  // landed
    const double t = (q.x_m - x0) / vx;
    EXPECT_NEAR(q.y_m, y0 + vy * t - 0.5 * g * t * t, 0.0002) << "x " << q.x_m;
    ++checked;
  }
  EXPECT_GT(checked, 20) << "the flight must last";
}

// At 150 % of the critical speed the normal force m omega^2 (R-r) - m g cos(beta) >= m g (2.25 - 1) > 0
// everywhere, so the ball stays pinned to the shell for whole revolutions.
TEST(Mill, BallAtOneHundredFiftyPercentOfCriticalStaysPinned) {
  const Scene s = lone_ball(1.5);
  Settings st;
  st.spinup_revolutions = 0;
  st.measured_revolutions = 2;
  st.samples_per_revolution = 200;
  st.snapshot_every_samples = 1;
  const RunRecord run = simulate(s, st, 1);
  ASSERT_GT(run.snapshots.size(), 300u);
  for (const Snapshot& sn : run.snapshots) {
    const ParticleState& p = sn.particles[0];
    ASSERT_TRUE(p.in_contact) << "t " << sn.time_s;
    EXPECT_NEAR(std::hypot(p.x_m, p.y_m), 0.115, 0.001);
  }
}

// No charge, no contact, no torque: the walls alone draw nothing (exactly zero, not merely small).
TEST(Mill, EmptyMillDrawsNoTorque) {
  Scene s = testing::small_mill(0, 4, 0.75);
  Settings st;
  st.spinup_revolutions = 0.1;
  st.measured_revolutions = 1;
  const RunRecord run = simulate(s, st, 1);
  EXPECT_EQ(run.particles, 0);
  EXPECT_EQ(run.torque_N_m.mean, 0.0);
  EXPECT_EQ(run.net_power_W.mean, 0.0);
  EXPECT_EQ(run.net_power_work_W.mean, 0.0);
}

// A charge of 150 balls with 4 lifters at 75 % critical, settled, 1 revolution of spin-up, 3 measured:
// P = omega T (seed 003 eq 5) and the walls' work rate (seed 000 eqs 1-2) agree within 1 % (they differ by the
// chord-vs-arc of the wall displacement and the sampling of the force within the step); in steady state the
// drive power equals the dissipation rate within 2 % (the rest is the window's change of mechanical energy and
// the integrator's O(dt^2) energy error); the charge sits on the rising (+x) side, and the torque equals the
// gravity torque M g x_cm of the charge's centre of mass within 2 % (balls accelerate little on average).
TEST(Mill, PowerFromTorqueEqualsWallWorkAndDissipation) {
  const Scene s = testing::small_mill(150, 4, 0.75);
  Settings st;
  st.spinup_revolutions = 1;
  st.measured_revolutions = 3;
  const RunRecord run = simulate(s, st, 3);
  const double p = run.net_power_W.mean;
  ASSERT_GT(p, 0.05);
  EXPECT_NEAR(run.net_power_work_W.mean, p, 0.01 * p);
  EXPECT_NEAR(run.dissipation_W.mean, run.net_power_work_W.mean, 0.02 * p);
  EXPECT_LT(std::abs(run.energy_balance_error), 0.02);
  EXPECT_GT(run.x_cm_m.mean, 0.0);
  const double gravity_torque = run.charge_mass_kg * 9.81 * run.x_cm_m.mean;
  EXPECT_NEAR(run.torque_N_m.mean, gravity_torque, 0.02 * gravity_torque);
  EXPECT_EQ(run.lifter_loads.size(), 4u);
  EXPECT_GT(run.collisions_per_s, 0.0);
}

// Helical lifters: a lifter's leading face is the strip u - (2 pi R / pitch) z = const on the unrolled shell,
// whose normal (1, -2 pi R / pitch) has an axial part of sign -pitch. The mill turns the face into the charge,
// so a positive pitch pushes the charge towards z = 0 and a negative one towards z = L. Straight bars push
// neither way. Mean z of the charge after 3 revolutions, L = 0.05 m: the shift must exceed 2 mm either way.
TEST(Mill, HelicalLiftersPushTheChargeAxiallyAsThePitchPredicts) {
  auto mean_z = [](double pitch) {
    const Scene s = testing::small_mill(100, 4, 0.75, pitch);
    Settings st;
    st.spinup_revolutions = 1;
    st.measured_revolutions = 2;
    const RunRecord run = simulate(s, st, 5);
    double z = 0;
    for (const Particle& p : run.final_particles) z += p.position_m.z();
    return z / static_cast<double>(run.final_particles.size());
  };
  const double L = 0.05;
  EXPECT_LT(mean_z(0.25), L / 2 - 0.002);
  EXPECT_GT(mean_z(-0.25), L / 2 + 0.002);
}

}  // namespace
}  // namespace liftopt::dem
