#pragma once
#include <cmath>

#include "dem/simulate.hpp"

// Small builders shared by the dem tests.
namespace liftopt::dem::testing {

inline Material glass(double e = 0.5, double mu = 0.5) {
  Material m;
  m.name = "glass";
  m.density_kg_m3 = 2500;
  m.kn_N_m = 1e5;
  m.ks_N_m = 1e5;
  m.youngs_modulus_Pa = 1e8;
  m.poisson_ratio = 0.25;
  m.restitution = e;
  m.friction = mu;
  m.rolling_friction = 0;
  return m;
}

inline double sphere_mass(double density, double r) { return density * 4.0 / 3.0 * M_PI * r * r * r; }

/// Settings for a run at rest: no settling, no spin-up, measured for duration_s, sampled every step unless told.
inline Settings rest_settings(double duration_s, double dt_s = 0, int batches = 1) {
  Settings s;
  s.timestep_s = dt_s;
  s.spinup_s = 0;
  s.measured_s = duration_s;
  s.batches = batches;
  s.sample_interval_s = 0;
  s.record_time_series = false;
  s.force_sample_capacity = 0;
  return s;
}

}  // namespace liftopt::dem::testing

namespace liftopt::dem::testing {

/// A small lab-like mill: D = 0.15 m, L = 0.05 m, `lifters` rectangular bars 5 x 10 mm, `balls` balls of 10 mm
/// glass (E = 1e8 Pa, softened so the time step is large), Hertz-Mindlin, at fraction_critical of Nc.
inline Scene small_mill(int balls, int lifters, double fraction_critical, double pitch_m = INFINITY) {
  Scene s;
  Material g = glass(0.5, 0.5);
  g.rolling_friction = 0.01;
  Material wall = g;
  wall.name = "steel-ish";
  wall.friction = 0.7;
  s.materials = {g, wall};
  s.contact = HertzMindlin{};
  geometry::MillGeometry m;
  m.diameter_m = 0.15;
  m.length_m = 0.05;
  m.lifter_rows[0].count = lifters;
  m.lifter_rows[0].profile = geometry::Rectangular{0.005, 0.010};
  m.lifter_rows[0].helical_pitch_m = pitch_m;
  s.mill = MillWalls{m, 1, 1, 1};
  if (balls > 0) s.media = {{0.010, 0, balls, 0}};
  const double nc_rpm = 42.3 / std::sqrt(0.15 - 0.010);
  s.mill_speed_rad_s = fraction_critical * nc_rpm * 2 * M_PI / 60;
  return s;
}

}  // namespace liftopt::dem::testing
