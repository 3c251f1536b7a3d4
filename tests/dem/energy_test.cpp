// Energy conservation and frictional sliding/rolling on a flat wall, against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {
using testing::glass;

// 500 spheres (r = 2.5 mm, E = 1e7 Pa: small and soft, so the run is cheap) in a closed 0.1 m box of six planes,
// random velocities up to 0.5 m/s, no gravity, no damping (e = 1), no friction: kinetic + elastic energy is
// conserved by the dynamics, and leapfrog keeps it to O(dt^2) without drift. dt = 5 % of the Rayleigh time gives
// ~15 steps over the fastest contacts; the bound set for it is 0.5 % drift over 100,000 steps.
TEST(Energy, ClosedBoxConservesEnergyWithoutDampingOrFriction) {
  Scene s;
  Material m = glass(1.0, 0.0);
  m.youngs_modulus_Pa = 1e7;
  s.materials = {m};
  s.contact = HertzMindlin{};
  s.gravity_m_s2 = core::Vec3::Zero();
  const double L = 0.1, r = 0.0025;
  for (int a = 0; a < 3; ++a) {
    core::Vec3 n = core::Vec3::Zero();
    n[a] = 1;
    s.planes.push_back(Plane{core::Vec3::Zero(), n, 0});
    s.planes.push_back(Plane{core::Vec3::Constant(L), -n, 0});
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 0; i < 8 && s.particles.size() < 500; ++i)
    for (int j = 0; j < 8 && s.particles.size() < 500; ++j)
      for (int k = 0; k < 8 && s.particles.size() < 500; ++k)
        s.particles.push_back(Particle{r, 0, core::Vec3(0.01 + 0.0115 * i, 0.01 + 0.0115 * j, 0.01 + 0.0115 * k),
                                       core::Vec3(u(rng), u(rng), u(rng)), core::Vec3::Zero()});
  Settings st = testing::rest_settings(0);
  st.timestep_fraction = 0.05;
  const double dt = automatic_timestep_s(s, st);
  st.measured_s = 100000 * dt;
  st.record_time_series = true;
  st.sample_interval_s = 1000 * dt;
  const RunRecord run = simulate(s, st, 1);
  ASSERT_GE(run.measured_steps, 99999);
  double e0 = 0;
  for (const Particle& p : s.particles) e0 += 0.5 * testing::sphere_mass(m.density_kg_m3, r) * p.velocity_m_s.squaredNorm();
  EXPECT_GT(run.collisions.size(), 1000u) << "the gas must actually collide";
  EXPECT_LT(std::abs(run.delta_mechanical_energy_J) / e0, 0.005);
  EXPECT_EQ(run.dissipated_total_J, 0.0);
}

// A sphere (r = 5 mm) launched at v0 = 1 m/s without spin on a plane, mu = 0.3, g = 9.81: friction mu m g slows
// it and spins it up until v = omega r, which happens at t* = 2 v0 / (7 mu g) = 0.0971 s with v = 5/7 v0.
// The sphere starts at its Hertz equilibrium overlap so it does not bounce. The shear spring's elastic
// compliance and the step (t* / 1000) make the onset of rolling measurable to ~1 %; 2 % tolerance.
TEST(Energy, SlidingSphereEndsRollingAtFiveSevenths) {
  for (const bool hertz : {true, false}) {
    Scene s;
    Material m = glass(0.5, 0.3);
    s.materials = {m};
    s.contact = hertz ? ContactModel{HertzMindlin{}} : ContactModel{Linear{}};
    const double r = 0.005, v0 = 1.0, g = 9.81, mass = testing::sphere_mass(m.density_kg_m3, r);
    const double es = m.youngs_modulus_Pa / (2 * (1 - m.poisson_ratio * m.poisson_ratio));
    const double d_eq = hertz ? std::pow(3 * mass * g / (4 * es * std::sqrt(r)), 2.0 / 3.0) : mass * g / (m.kn_N_m / 2);
    s.particles.push_back(Particle{r, 0, core::Vec3(0, r - d_eq, 0), core::Vec3(v0, 0, 0), core::Vec3::Zero()});
    s.planes.push_back(Plane{core::Vec3::Zero(), core::Vec3::UnitY(), 0});
    const double t_star = 2 * v0 / (7 * 0.3 * g);
    Settings st = testing::rest_settings(2 * t_star, t_star / 1000);
    st.record_time_series = false;
    st.snapshot_every_samples = 1;
    st.sample_interval_s = t_star / 500;
    const RunRecord run = simulate(s, st, 1);
    double t_roll = -1;
    for (const Snapshot& sn : run.snapshots) {
      const ParticleState& p = sn.particles[0];
      if (std::abs(p.vx_m_s + p.wz_rad_s * r) < 0.005 * v0) {  // slip speed at the contact point
        t_roll = sn.time_s;
        break;
      }
    }
    EXPECT_NEAR(t_roll, t_star, 0.02 * t_star) << "hertz " << hertz;
    EXPECT_NEAR(run.final_particles[0].velocity_m_s.x(), 5.0 / 7.0 * v0, 0.01 * v0) << "hertz " << hertz;
  }
}

// A sphere rolling without slip at v0 = 0.5 m/s (omega = -v0/r) on a plane with rolling friction mu_r = 0.05:
// the constant directional torque mu_r r m g decelerates it at (5/7) mu_r g (torque balance with the static
// friction that keeps it rolling), so v(t) = v0 - (5/7) mu_r g t and it stops at t_s = 7 v0 / (5 mu_r g) = 1.43 s.
// Checked at t_s / 2 (v = v0 / 2 within 2 %) and after t_s (at rest within 1 % of v0: the torque's sign
// chatter at rest is bounded by mu_r r m g dt / I per step).
TEST(Energy, RollingFrictionStopsARollingSphereAtThePredictedRate) {
  Scene s;
  Material m = glass(0.5, 0.5);
  m.rolling_friction = 0.05;
  s.materials = {m};
  s.contact = HertzMindlin{};
  const double r = 0.005, v0 = 0.5, g = 9.81, mass = testing::sphere_mass(m.density_kg_m3, r);
  const double es = m.youngs_modulus_Pa / (2 * (1 - m.poisson_ratio * m.poisson_ratio));
  const double d_eq = std::pow(3 * mass * g / (4 * es * std::sqrt(r)), 2.0 / 3.0);
  s.particles.push_back(Particle{r, 0, core::Vec3(0, r - d_eq, 0), core::Vec3(v0, 0, 0), core::Vec3(0, 0, -v0 / r)});
  s.planes.push_back(Plane{core::Vec3::Zero(), core::Vec3::UnitY(), 0});
  const double t_s = 7 * v0 / (5 * 0.05 * g);
  Settings half = testing::rest_settings(t_s / 2, 2e-5);
  const RunRecord a = simulate(s, half, 1);
  EXPECT_NEAR(a.final_particles[0].velocity_m_s.x(), v0 / 2, 0.02 * v0 / 2);
  Settings full = testing::rest_settings(1.2 * t_s, 2e-5);
  const RunRecord b = simulate(s, full, 1);
  EXPECT_LT(std::abs(b.final_particles[0].velocity_m_s.x()), 0.01 * v0);
  EXPECT_GT(b.dissipated_J[static_cast<int>(Mechanism::rolling_friction)][static_cast<int>(PairKind::ball_plane)],
            0.9 * 0.5 * mass * v0 * v0 * 1.4) << "the rolling torque takes the (7/5) (1/2) m v0^2 of a rolling sphere";
}

}  // namespace
}  // namespace liftopt::dem
