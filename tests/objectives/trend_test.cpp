// Trends the papers report, asserted on short DEM runs of small mills (not golden numbers).
//
// The speed sweep uses a 150 mm mill, 50 mm long, with 8 rectangular lifters 8 x 10 mm and 200 glass balls of
// 10 mm (12 % solid fill, about 20 % bulk), Hertz-Mindlin with E softened to 1e8 Pa so the time step is large.
// Each run settles, spins up one revolution (eight above critical) and measures two. The lab-mill runs use seed 000's mill (590 balls,
// 71 rpm) with the same softened Hertz-Mindlin contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/units.hpp"
#include "dem/simulate.hpp"
#include "objectives/mill_objectives.hpp"
#include "test_mills.hpp"

namespace {

using namespace liftopt;

using liftopt::testing::glass;

struct Outcome {
  dem::RunRecord run;
  objectives::MillObjectives o;
};

Outcome run(const dem::Scene& scene, double spinup_rev, double measured_rev) {
  dem::Settings s;
  s.spinup_revolutions = spinup_rev;
  s.measured_revolutions = measured_rev;
  s.samples_per_revolution = 72;
  s.snapshot_every_samples = 1;
  s.threads = 1;
  Outcome out;
  out.run = dem::simulate(scene, s, /*seed=*/7);
  out.o = objectives::compute_objectives(out.run, scene);
  return out;
}

dem::Scene small_mill(double fraction_critical, int lifters) { return liftopt::testing::small_glass_mill(fraction_critical, lifters, 200); }

dem::Scene lab_mill(double lifter_height_m) {
  dem::Scene s;
  dem::Material wall = glass(0.85);
  wall.poisson_ratio = 0.35;
  s.materials = {glass(0.25), glass(0.45), wall};
  s.contact = dem::HertzMindlin{};
  geometry::MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.20;
  m.lifter_rows[0].count = 4;
  m.lifter_rows[0].profile = geometry::Rectangular{lifter_height_m, 0.020};
  s.mill = dem::MillWalls{m, 2, 2, 2};
  s.media = {{0.025, 0, 90, 0}, {0.016, 1, 500, 0}};
  s.mill_speed_rad_s = core::rpm_to_rad_s(71);
  return s;
}

/// Each scenario is simulated once and shared by the tests that read it.
const Outcome& speed_run(double fraction) {
  static std::map<double, Outcome> cache;
  auto it = cache.find(fraction);
  // Above critical the ring takes several revolutions to settle into rigid rotation (0.35 s each at 150 %): spin up longer there.
  if (it == cache.end()) it = cache.emplace(fraction, run(small_mill(fraction, 8), fraction > 1 ? 8 : 1, 2)).first;
  return it->second;
}

const Outcome& lab_run(double lifter_height_m) {
  static std::map<double, Outcome> cache;
  auto it = cache.find(lifter_height_m);
  if (it == cache.end()) it = cache.emplace(lifter_height_m, run(lab_mill(lifter_height_m), 1, 3)).first;
  return it->second;
}

}  // namespace

// Power rises with speed while the charge is lifted further (seed 003 Fig. 6, 60-100 % of critical), and collapses
// once the charge centrifuges: a ring turning with the shell has its centre of mass near the axis, so the gravity
// torque M g x_cm is small. "Near zero" is measured against the torque scale of the charge, M g R omega = 3.4 W:
// the ring's power must be under 5 % of it (its centre of mass within 5 % of R of the axis), and under a third
// of the 0.54 W drawn at 75 %. The residual is the balls rattling in the lifter pockets as gravity turns round
// them, and it scatters with the seed: 0.053-0.132 W (1.6-3.9 %, mean 2.4 %) over seeds 7-13 and three kernel
// builds. A 3 % limit, set from one run (1.9 %), failed for seed 11 on the old kernel; 5 % is above that scatter
// and still far below what a charge that does not centrifuge draws.
// ctest runs every TEST in a process of its own, so the assertions on one set of runs share one TEST.
TEST(SpeedTrend, PowerCataractingAndRegimeAcrossSpeeds) {
  const double p50 = speed_run(0.50).o.net_power_W.mean;
  const double p75 = speed_run(0.75).o.net_power_W.mean;
  const auto& ring = speed_run(1.50);
  const double p150 = ring.o.net_power_W.mean;
  const double scale_W = ring.run.charge_mass_kg * 9.81 * 0.075 * ring.run.mill_speed_rad_s;
  EXPECT_GT(p75, p50) << "P(50 %) = " << p50 << " W, P(75 %) = " << p75 << " W";
  EXPECT_LT(p150, p75 / 3) << "P(150 %) = " << p150 << " W, P(75 %) = " << p75 << " W";
  EXPECT_LT(std::abs(p150), 0.05 * scale_W) << "P(150 %) = " << p150 << " W, M g R omega = " << scale_W << " W";
  EXPECT_EQ(ring.o.regime, objectives::Regime::centrifuging) << ring.o.regime_reason;

  // At 30 % of critical the charge only slides and cascades: hardly any mass is in free flight. At 85 % the
  // lifters throw balls: the airborne fraction is clearly positive (above the 3 % at which we call it cataracting).
  EXPECT_LT(speed_run(0.30).o.cataracting_fraction.mean, 0.01) << speed_run(0.30).o.regime_reason;
  EXPECT_GT(speed_run(0.85).o.cataracting_fraction.mean, 0.03) << speed_run(0.85).o.regime_reason;

  // The regime of a speed sweep: cascading (or rolling) below, cataracting above, centrifuging beyond critical.
  const auto low = speed_run(0.30).o.regime;
  EXPECT_TRUE(low == objectives::Regime::cascading || low == objectives::Regime::rolling)
      << objectives::regime_name(low) << ": " << speed_run(0.30).o.regime_reason;
  EXPECT_EQ(speed_run(0.85).o.regime, objectives::Regime::cataracting) << speed_run(0.85).o.regime_reason;
  EXPECT_EQ(speed_run(1.50).o.regime, objectives::Regime::centrifuging) << speed_run(1.50).o.regime_reason;

  // The bed's shoulder (objectives/charge_profile.hpp) rises with speed: a faster shell carries the packed charge
  // further before it shears off (for the outermost layer, Davis' release cos(beta) = phi^2 rises with phi). From
  // the bed at 30 % of critical (7.6 ± 0.6 deg) to 50 % (13.6 ± 0.1 deg) it must rise by more than three
  // combined standard errors; the toe stays on the descending side (250-267 deg measured). Not asserted: at 85 %
  // the bed shrinks again (shoulder 1.8 deg, toe 267 deg), as 40 % of the mass now turns with the shell in the
  // pockets (17 % above the axis), which the layer analysis leaves out by design. The centrifuging ring covers
  // the shell layer all round: it has neither toe nor shoulder.
  const auto& slow = speed_run(0.30).o;
  const auto& faster = speed_run(0.50).o;
  EXPECT_GT(faster.shoulder_angle_deg.mean - slow.shoulder_angle_deg.mean,
            3 * std::hypot(slow.shoulder_angle_deg.stderr_, faster.shoulder_angle_deg.stderr_))
      << "shoulder 30 % " << slow.shoulder_angle_deg.mean << " ± " << slow.shoulder_angle_deg.stderr_ << " deg, 50 % "
      << faster.shoulder_angle_deg.mean << " ± " << faster.shoulder_angle_deg.stderr_ << " deg";
  for (double f : {0.30, 0.50, 0.75, 0.85}) {
    const double toe = speed_run(f).o.toe_angle_deg.mean;
    EXPECT_GT(toe, 180) << "phi " << f;
    EXPECT_LT(toe, 270) << "phi " << f;
  }
  EXPECT_TRUE(std::isnan(ring.o.shoulder_angle_deg.mean)) << ring.o.shoulder_angle_deg.mean;
  EXPECT_TRUE(std::isnan(ring.o.toe_angle_deg.mean)) << ring.o.toe_angle_deg.mean;
}

// Seed 000 Figure 4: in the lab mill at 71 rpm, 8 mm lifters give more kinetic energy than 4 mm ones (0.71-0.80 J
// against 0.054-0.072 J in PFC3D) and throw more balls. Power is deliberately not asserted: whether it rises or
// falls with lifter height depends on speed, and LIGGGHTS finds it falling here (bench/liggghts/README.md).
// Each difference must exceed three combined standard errors.
TEST(LabMillTrend, TallerLiftersGiveMoreKineticEnergyAndMoreCataracting) {
  const auto& low = lab_run(0.004).o;
  const auto& high = lab_run(0.008).o;
  auto separated = [](const dem::Estimate& a, const dem::Estimate& b) {
    return b.mean - a.mean > 3 * std::hypot(a.stderr_, b.stderr_);
  };
  EXPECT_TRUE(separated(low.kinetic_energy_J, high.kinetic_energy_J))
      << "KE 4 mm " << low.kinetic_energy_J.mean << " ± " << low.kinetic_energy_J.stderr_ << " J, 8 mm "
      << high.kinetic_energy_J.mean << " ± " << high.kinetic_energy_J.stderr_ << " J";
  EXPECT_TRUE(separated(low.cataracting_fraction, high.cataracting_fraction))
      << "cataracting 4 mm " << low.cataracting_fraction.mean << ", 8 mm " << high.cataracting_fraction.mean;

  // The two independent power measurements agree (seed 003 eq 5 against seed 000 eqs 1-2).
  for (double h : {0.004, 0.008}) {
    const auto& o = lab_run(h).o;
    EXPECT_NEAR(o.net_power_work_W.mean, o.net_power_W.mean, 0.01 * std::abs(o.net_power_W.mean)) << "lifter " << h;
  }
}
