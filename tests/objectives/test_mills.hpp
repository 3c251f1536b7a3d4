#pragma once
#include "core/units.hpp"
#include "dem/model.hpp"
#include "dem/scene.hpp"
#include "geometry/profiles.hpp"

/// Materials and a small mill shared by the objectives' DEM tests (trend and golden runs).
namespace liftopt::testing {

/// Soft glass (E = 1e8 Pa, softened for a long time step), restitution 0.5, rolling friction 0.01.
inline dem::Material glass(double friction) {
  dem::Material m;
  m.name = "glass";
  m.density_kg_m3 = 2500;
  m.youngs_modulus_Pa = 1e8;
  m.poisson_ratio = 0.25;
  m.restitution = 0.5;
  m.friction = friction;
  m.rolling_friction = 0.01;
  return m;
}

/// A 150 x 50 mm mill with `lifters` rectangular 8 x 10 mm bars (glass, friction 0.7) and `balls` glass balls of
/// 10 mm (friction 0.5), Hertz-Mindlin, at `fraction_critical` of the critical speed.
inline dem::Scene small_glass_mill(double fraction_critical, int lifters, int balls) {
  dem::Scene s;
  s.materials = {glass(0.5), glass(0.7)};
  s.contact = dem::HertzMindlin{};
  geometry::MillGeometry m;
  m.diameter_m = 0.15;
  m.length_m = 0.05;
  m.lifter_rows[0].count = lifters;
  m.lifter_rows[0].profile = geometry::Rectangular{0.008, 0.010};
  s.mill = dem::MillWalls{m, 1, 1, 1};
  s.media = {{0.010, 0, balls, 0}};
  s.mill_speed_rad_s = core::rpm_to_rad_s(fraction_critical * core::critical_speed_rpm(0.15, 0.010));
  return s;
}

}  // namespace liftopt::testing
