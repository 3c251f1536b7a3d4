// Head-on impacts against closed forms: the linear spring-dashpot's contact time and exact restitution, and the
// Hertz contact duration and restitution.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {
using testing::glass;
using testing::rest_settings;

// Two equal spheres (r = 5 mm, glass 2500 kg/m3) approach at +-v0 along x, no gravity.
Scene two_spheres(const ContactModel& model, const Material& m, double v0) {
  Scene s;
  s.materials = {m};
  s.contact = model;
  s.gravity_m_s2 = core::Vec3::Zero();
  const double r = 0.005;
  s.particles.push_back(Particle{r, 0, core::Vec3(-r - 1e-5, 0, 0), core::Vec3(v0, 0, 0), core::Vec3::Zero()});
  s.particles.push_back(Particle{r, 0, core::Vec3(r + 1e-5, 0, 0), core::Vec3(-v0, 0, 0), core::Vec3::Zero()});
  return s;
}

// A sphere falls onto the plane y = 0 at v0, no gravity.
Scene sphere_on_wall(const ContactModel& model, const Material& m, double v0) {
  Scene s;
  s.materials = {m};
  s.contact = model;
  s.gravity_m_s2 = core::Vec3::Zero();
  const double r = 0.005;
  s.particles.push_back(Particle{r, 0, core::Vec3(0, r + 1e-5, 0), core::Vec3(0, -v0, 0), core::Vec3::Zero()});
  s.planes.push_back(Plane{core::Vec3::Zero(), core::Vec3::UnitY(), 0});
  return s;
}

// Linear model, m* = m/2 (two spheres) or m (wall); k = kn/2 in series (both bodies glass, kn 1e5 N/m).
// c = 2 sqrt(m* k) (-ln e)/sqrt(ln^2 e + pi^2) makes the half-period of the damped oscillator
// t_c = pi / sqrt(k/m* - (c/2m*)^2) and the rebound exactly e v0. dt = t_c / 2000 resolves t_c to 0.05 %, so
// 0.2 % on t_c and 0.5 % on e are integration-error margins (the contact ends between two steps).
TEST(Impact, LinearContactTimeAndRestitution) {
  for (const bool wall : {false, true}) {
    for (const double e : {0.3, 0.6, 0.9}) {
      const Material m = glass(e, 0.0);
      const double r = 0.005, mass = testing::sphere_mass(m.density_kg_m3, r);
      const double ms = wall ? mass : mass / 2, k = m.kn_N_m / 2;
      const double l = std::log(e), c = 2 * std::sqrt(ms * k) * (-l) / std::sqrt(l * l + M_PI * M_PI);
      const double tc = M_PI / std::sqrt(k / ms - std::pow(c / (2 * ms), 2));
      const double v0 = 0.5;
      const Scene scene = wall ? sphere_on_wall(Linear{}, m, v0) : two_spheres(Linear{}, m, v0);
      const RunRecord r1 = simulate(scene, rest_settings(3 * tc, tc / 2000), 1);
      ASSERT_EQ(r1.collisions.size(), wall ? 1u : 1u) << "one collision expected";
      EXPECT_NEAR(r1.collisions[0].duration_s, tc, 0.002 * tc) << "wall " << wall << " e " << e;
      const double v1 = wall ? r1.final_particles[0].velocity_m_s.y() : r1.final_particles[1].velocity_m_s.x();
      EXPECT_NEAR(v1 / v0, e, 0.005 * e) << "wall " << wall << " e " << e;
    }
  }
}

// Hertz: undamped contact duration 2.87 (m*^2 / (R* E*^2 v))^(1/5) (Johnson, Contact Mechanics 11.2, v the
// approach speed). For glass E 1e8 Pa, nu 0.25: E* = E / (2 (1 - nu^2)) between two spheres, E/(1 - nu^2)
// against a wall of the same material (two compliances, as LIGGGHTS' wall of a given material);
// R* = r/2 (spheres) or r (wall). e = 1 gives no damping; dt = t_c / 1000 resolves it to 0.1 %; 2 % is the
// tolerance.
TEST(Impact, HertzDurationAndRestitution) {
  const double r = 0.005, v = 0.5;
  for (const bool wall : {false, true}) {
    const Material m = glass(1.0, 0.0);
    const double mass = testing::sphere_mass(m.density_kg_m3, r);
    const double es1 = m.youngs_modulus_Pa / (1 - m.poisson_ratio * m.poisson_ratio) / 2;
    const double ms = wall ? mass : mass / 2, rs = wall ? r : r / 2;
    const double vrel = wall ? v : 2 * v;
    const double tc = 2.87 * std::pow(ms * ms / (rs * es1 * es1 * vrel), 0.2);
    const Scene scene = wall ? sphere_on_wall(HertzMindlin{}, m, v) : two_spheres(HertzMindlin{}, m, v);
    const RunRecord run = simulate(scene, rest_settings(3 * tc, tc / 1000), 1);
    ASSERT_EQ(run.collisions.size(), 1u);
    EXPECT_NEAR(run.collisions[0].duration_s, tc, 0.02 * tc) << "wall " << wall;
    // e = 1: the rebound keeps the speed (energy conserved to the integrator's accuracy)
    const double v1 = wall ? run.final_particles[0].velocity_m_s.y() : run.final_particles[1].velocity_m_s.x();
    EXPECT_NEAR(v1, v, 1e-3 * v);
  }
  // Damped: the Hertz-Mindlin damping of seed 003 (gamma = -2 sqrt(5/6) beta sqrt(Sn m*)) recovers e within 3 %
  // over e = 0.2 ... 0.9 (Tsuji-type damping: the rebound ratio does not depend on the impact speed).
  for (const double e : {0.2, 0.3, 0.5, 0.7, 0.9}) {
    for (const bool wall : {false, true}) {
      const Material m = glass(e, 0.0);
      const Scene scene = wall ? sphere_on_wall(HertzMindlin{}, m, v) : two_spheres(HertzMindlin{}, m, v);
      const RunRecord run = simulate(scene, rest_settings(2e-3, 1e-7), 1);
      const double v1 = wall ? run.final_particles[0].velocity_m_s.y() : run.final_particles[1].velocity_m_s.x();
      EXPECT_NEAR(v1 / v, e, 0.03 * e) << "e " << e << " wall " << wall;
    }
  }
}

}  // namespace
}  // namespace liftopt::dem

namespace liftopt::dem {
namespace {
// The energy a collision is recorded to dissipate equals the kinetic energy it removes, 1/2 m* (v0^2 - v1^2) of
// the relative motion (no friction, head-on). dt = 1/50 of the contact time, as in a production run.
TEST(Impact, DissipationAccountingMatchesLostKineticEnergy) {
  for (const double e : {0.2, 0.5, 0.8}) {
    for (const bool hertz : {true, false}) {
      const Material m = glass(e, 0.0);
      const double r = 0.005, mass = testing::sphere_mass(m.density_kg_m3, r), v = 0.5;
      const ContactModel model = hertz ? ContactModel{HertzMindlin{}} : ContactModel{Linear{}};
      Scene scene = sphere_on_wall(model, m, v);
      const double tc = hertz ? 2.87 * std::pow(mass * mass / (r * std::pow(m.youngs_modulus_Pa / (1 - 0.0625) / 2, 2) * v), 0.2)
                              : M_PI * std::sqrt(mass / (m.kn_N_m / 2));
      const RunRecord run = simulate(scene, rest_settings(3 * tc, tc / 50), 1);
      ASSERT_EQ(run.collisions.size(), 1u);
      const double v1 = run.final_particles[0].velocity_m_s.norm();
      const double lost = 0.5 * mass * (v * v - v1 * v1);
      EXPECT_NEAR(run.collisions[0].dissipated_J, lost, 0.005 * lost) << "e " << e << " hertz " << hertz;
    }
  }
}
}  // namespace
}  // namespace liftopt::dem
