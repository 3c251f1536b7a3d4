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
