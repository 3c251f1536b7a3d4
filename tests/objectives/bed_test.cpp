// Toe and shoulder of the bed (objectives/charge_profile.hpp) on synthetic snapshots whose bed boundary is known.
//
// The mill: R = 125 mm, L = 50 mm, 10 mm balls (so the shell layer is 20 mm thick), turning at 6 rad/s for three
// revolutions, 50 snapshots each. The bed is a packed annular sector between the toe at 223.3 deg and the
// shoulder at 41.7 deg (counter-clockwise through the bottom, 178.4 deg of shell): four rings of balls from the
// layer's outer radius inwards, five rows along the axis, evenly spaced so that they fill the sector end to end.
// Every snapshot moves both ends by up to ± 2.5 deg (uniform, so the truth is the mean), which also moves the
// balls against the bins and gives the batches some scatter. Around
// it, balls that are not the bed and must not move its ends:
// - in the lifter pockets: three per row at each of the four lifters, in contact, turning with the shell; past
//   the shoulder (41.7-170 deg) they are the charge carried over the top. Two lie on the shell below the lifter
//   tips, outside the layer, the third on them reaches half into it. They are near the shell and turn with it,
//   so the old percentile of the carried balls put the shoulder among them (far past 41.7 deg);
// - in free flight through the layer on the descending side (20 balls, no contact since before the window);
// - touching each other in the air there (10 balls in contact, so not recognised as in flight).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.hpp"
#include "objectives/mill_objectives.hpp"

namespace {

using namespace liftopt;

constexpr double R = 0.125, L = 0.05, r = 0.005, omega = 6.0;
constexpr double toe_deg = 223.3, shoulder_deg = 41.7;  // the truth, away from the 5 deg bins' edges
constexpr int revolutions = 3, per_revolution = 50, rows = 5;

struct Case {
  dem::Scene scene;
  dem::RunRecord run;
};

dem::ParticleState ball(double x, double y, double z, double vx, double vy, bool contact, double since_s) {
  return {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z), static_cast<float>(vx), static_cast<float>(vy),
          0.f, 0.f, 0.f, 0.f, static_cast<float>(r), static_cast<float>(since_s), 0, contact};
}

/// A ball at lab angle `deg` and radius `rho`, turning with the shell.
dem::ParticleState carried(double deg, double rho, double z) {
  const double a = core::deg_to_rad(deg), x = rho * std::cos(a), y = rho * std::sin(a);
  return ball(x, y, z, -omega * y, omega * x, true, 0);
}

/// `lifter_height_m` = 0: a plain shell. `others`: add the pocket, airborne and colliding balls.
Case synthetic_bed(double lifter_height_m, bool others) {
  Case c;
  dem::Material glass;
  glass.name = "glass";
  c.scene.materials = {glass};
  geometry::MillGeometry m;
  m.diameter_m = 2 * R;
  m.length_m = L;
  m.lifter_rows[0].count = lifter_height_m > 0 ? 4 : 0;
  m.lifter_rows[0].profile = geometry::Rectangular{lifter_height_m > 0 ? lifter_height_m : 0.01, 0.010};
  c.scene.mill = dem::MillWalls{m, 0, 0, 0};
  c.scene.mill_speed_rad_s = omega;

  const double period = 2 * core::pi / omega, tip = R - lifter_height_m;
  c.run.mill_speed_rad_s = omega;
  c.run.measured_time_s = revolutions * period;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-2.5, 2.5), unit(0.0, 1.0);
  for (int k = 0; k < revolutions * per_revolution; ++k) {
    dem::Snapshot s;
    s.time_s = (k + 0.5) * period / per_revolution;
    s.mill_angle_rad = omega * s.time_s;
    const double from = toe_deg + jitter(rng), to = shoulder_deg + 360 + jitter(rng);
    for (int ring = 0; ring < 4; ++ring) {
      const double rho = tip - r - 2 * r * ring;
      // Nominal count (fixed, so every snapshot has the same particles): the sector's arc over a diameter.
      const int n = static_cast<int>(core::deg_to_rad(shoulder_deg + 360 - toe_deg) * rho / (2 * r));
      const double step = (to - from) / n;
      for (int j = 0; j < n; ++j)
        for (int z = 0; z < rows; ++z) s.particles.push_back(carried(from + (j + 0.5) * step, rho, (z + 0.5) * L / rows));
    }
    if (others) {
      const double mill_deg = core::rad_to_deg(s.mill_angle_rad);
      for (int lifter = 0; lifter < 4; ++lifter) {
        const double at = std::fmod(mill_deg + 90.0 * lifter, 360.0);
        const bool loaded = at > shoulder_deg && at < 170;
        for (int z = 0; z < rows; ++z)
          for (int b = 0; b < 3; ++b) {
            const double zz = (z + 0.5) * L / rows;
            if (lifter_height_m == 0 || (!loaded && !(at > 170 && at < toe_deg))) {
              // In the bed (or, on a plain shell, not carried at all): deep inside it, out of the layer.
              s.particles.push_back(carried(300 + 5 * lifter + b, 0.04, zz));
            } else if (loaded) {
              // Held in the pocket in front of the lifter's leading face: two on the shell, one on top.
              const double rho = b < 2 ? R - r : R - 3 * r;
              s.particles.push_back(carried(at + 3 + 4.5 * (b % 2), rho, zz));
            } else {
              // Empty pocket on the descending side: the balls have joined the bed's interior.
              s.particles.push_back(carried(280 + 5 * lifter + b, 0.045, zz));
            }
          }
      }
      for (int b = 0; b < 30; ++b) {
        const double a = core::deg_to_rad(100 + 100 * unit(rng)), rho = tip - 2 * r * (0.5 + 1.5 * unit(rng));
        const bool flying = b < 20;  // the rest touch one another in the air
        s.particles.push_back(ball(rho * std::cos(a), rho * std::sin(a), L * unit(rng), -1.0, -2.0, !flying,
                                   flying ? s.time_s + 1.0 : 0.0));
      }
    }
    c.run.snapshots.push_back(std::move(s));
  }
  return c;
}

}  // namespace

// The ends come out within one bin (5 deg) of the truth, with a standard error from the three revolutions; the
// balls that are not the bed move neither end by more than 0.5 deg.
TEST(BedEnds, SyntheticBedWithLiftersWithinABinOfTheTruth) {
  const Case with = synthetic_bed(0.015, true), bare = synthetic_bed(0.015, false);
  const objectives::MillObjectives o = objectives::compute_objectives(with.run, with.scene);
  const objectives::MillObjectives b = objectives::compute_objectives(bare.run, bare.scene);
  EXPECT_NEAR(o.toe_angle_deg.mean, toe_deg, 5.0);
  EXPECT_NEAR(o.shoulder_angle_deg.mean, shoulder_deg, 5.0);
  EXPECT_EQ(o.toe_angle_deg.batches, revolutions);
  EXPECT_EQ(o.shoulder_angle_deg.batches, revolutions);
  EXPECT_GT(o.toe_angle_deg.stderr_, 0.0);
  EXPECT_LT(o.toe_angle_deg.stderr_, 1.0);
  EXPECT_LT(o.shoulder_angle_deg.stderr_, 1.0);
  EXPECT_NEAR(o.toe_angle_deg.mean, b.toe_angle_deg.mean, 0.5);
  EXPECT_NEAR(o.shoulder_angle_deg.mean, b.shoulder_angle_deg.mean, 0.5);
}

// Without lifters the layer starts at the shell itself.
TEST(BedEnds, SyntheticBedOnAPlainShellWithinABinOfTheTruth) {
  const Case c = synthetic_bed(0.0, true);
  const objectives::MillObjectives o = objectives::compute_objectives(c.run, c.scene);
  EXPECT_NEAR(o.toe_angle_deg.mean, toe_deg, 5.0);
  EXPECT_NEAR(o.shoulder_angle_deg.mean, shoulder_deg, 5.0);
}

// A layer covered all round (a centrifuging ring) has no toe and no shoulder.
TEST(BedEnds, RingCoveringTheLayerHasNoEnds) {
  Case c = synthetic_bed(0.015, false);
  for (auto& s : c.run.snapshots) {
    s.particles.clear();
    for (int j = 0; j < 150; ++j)
      for (int z = 0; z < rows; ++z) s.particles.push_back(carried(j * 2.4, 0.105, (z + 0.5) * L / rows));
  }
  const objectives::MillObjectives o = objectives::compute_objectives(c.run, c.scene);
  EXPECT_TRUE(std::isnan(o.toe_angle_deg.mean)) << o.toe_angle_deg.mean;
  EXPECT_TRUE(std::isnan(o.shoulder_angle_deg.mean)) << o.shoulder_angle_deg.mean;
}
