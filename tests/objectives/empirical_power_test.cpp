#include "objectives/empirical_power.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/units.hpp"

namespace lo = liftopt::objectives;
using liftopt::core::deg_to_rad;
using liftopt::core::pi;

// A segment charge of half the cross-section is a half disc: Theta = pi, centroid at 4R/(3 pi).
TEST(ChargeSegment, HalfFillIsHalfDisc) {
  EXPECT_NEAR(lo::charge_angle_rad(0.5), pi, 1e-12);
  EXPECT_NEAR(lo::charge_centroid_radius_m(0.125, 0.5), 4 * 0.125 / (3 * pi), 1e-12);
  // Theta = 120 deg holds (2.0943951 - 0.8660254) / (2 pi) = 0.1955011 of the section.
  EXPECT_NEAR(lo::charge_angle_rad(0.19550110947788527), 2 * pi / 3, 1e-12);
  EXPECT_THROW(lo::charge_angle_rad(1.0), liftopt::core::InputError);
}

// Seed 002 eq 1 by hand: m = 10 kg, r = 0.125 m, n = 60 rpm, Theta = 120 deg, beta = 30 deg,
// phi = 0.195501109 (the fill of that segment): m g r n = 10 * 9.81 * 0.125 * 60 = 735.75;
// sin^3(60 deg) = 0.649519053; sin(30 deg) = 0.5; 45 phi = 8.797549926;
// N_e = 735.75 * 0.649519053 * 0.5 / 8.797549926 = 27.16004155 W.
TEST(LowSpeedPower, MatchesHandCalculation) {
  const double w = liftopt::core::rpm_to_rad_s(60);
  EXPECT_NEAR(lo::low_speed_power_W(10, 0.125, w, 2 * pi / 3, deg_to_rad(30), 0.19550110947788527), 27.16004155, 1e-7);
}

// Eq 1 is the gravity torque m g r_u sin(beta) of a segment charge times omega (r_u its centroid radius), which
// is eq 12 of seed 004 with r_g = r_u and alpha = beta. The two printed formulas must therefore agree to
// rounding for any fill when phi is the segment's own fill; a wrong constant (45, the cube, rpm vs rad/s)
// breaks this by a large factor.
TEST(LowSpeedPower, EqualsTorqueArmFormulaForASegmentCharge) {
  const double R = 0.125, m = 7.5, w = 6.0;
  for (double fill : {0.1, 0.25, 0.35, 0.5}) {
    const double theta = lo::charge_angle_rad(fill);
    for (double beta_deg : {20.0, 35.0}) {
      const double eq1 = lo::low_speed_power_W(m, R, w, theta, deg_to_rad(beta_deg), fill);
      const double eq12 = lo::torque_arm_power_W(m, lo::charge_centroid_radius_m(R, fill), deg_to_rad(beta_deg), w);
      EXPECT_NEAR(eq1, eq12, 1e-10 * eq12) << "fill " << fill << " beta " << beta_deg;
    }
  }
}

// Seed 004 eqs 11-12 by hand: M_b = 10 kg, r_g = 0.05 m, alpha = 30 deg, N = 1 rev/s:
// T = 10 * 9.81 * 0.05 * 0.5 = 2.4525 N m; P = 2 pi * 1 * 2.4525 = 15.40951197 W.
TEST(TorqueArmPower, MatchesHandCalculation) {
  EXPECT_NEAR(lo::torque_arm_power_W(10, 0.05, deg_to_rad(30), 2 * pi), 15.40951197, 1e-7);
}

// Bond / Rowland-Kjos by hand, D = 4 m, Vp = 0.4, Cs = 0.75, B = 75 mm, 100 t of balls, wet overflow:
// D^0.3 = 1.515716566; 3.2 - 3 Vp = 2.0; 2^(9 - 7.5) = 2.828427125, 1 - 0.1/2.828427125 = 0.964644661;
// 4.879 * 1.515716566 * 2.0 * 0.75 * 0.964644661 = 10.70058299 kW/t;
// Ss (D > 3.3 m) = 1.102 * (75 - 50) / 50.8 = 0.542322835 kW/t; total 11.24290582 kW/t = W/kg;
// times 100 000 kg = 1 124 290.58 W; dry grate discharge x 1.08 = 1 214 233.83 W.
TEST(BondPower, LargeMillMatchesHandCalculation) {
  const lo::BondPower p = lo::bond_ball_mill_power(4.0, 0.40, 0.75, 0.075, 1.0e5);
  EXPECT_NEAR(p.specific_power_W_per_kg, 11.24290582, 1e-7);
  EXPECT_NEAR(p.power_W, 1124290.58, 0.01);
  EXPECT_TRUE(p.within_validity);
  EXPECT_TRUE(p.validity_notes.empty());
  EXPECT_NEAR(lo::bond_ball_mill_power(4.0, 0.40, 0.75, 0.075, 1.0e5, lo::BondMillType::dry_grate).power_W, 1214233.83, 0.01);
}

// Below D = 3.3 m there is no ball-size term: D = 3 m, Vp = 0.4, Cs = 0.75:
// 4.879 * 1.390389170 * 2.0 * 0.75 * 0.964644661 = 9.815802658 kW/t, whatever the ball size.
TEST(BondPower, NoBallSizeTermBelow3p3Metres) {
  EXPECT_NEAR(lo::bond_ball_mill_power(3.0, 0.40, 0.75, 0.050, 1.0).power_W, 9.815802658, 1e-8);
  EXPECT_NEAR(lo::bond_ball_mill_power(3.0, 0.40, 0.75, 0.090, 1.0).power_W, 9.815802658, 1e-8);
}

// The 0.25 m lab mill is far outside Bond's industrial data: the value is still returned, flagged.
// D = 0.25 m, Vp = 0.3, Cs = 0.8, 12 kg of balls: D^0.3 = 0.659753955; 3.2 - 0.9 = 2.3; 2^(9-8) = 2,
// 1 - 0.05 = 0.95; 4.879 * 0.659753955 * 2.3 * 0.8 * 0.95 = 5.626706330 W/kg; times 12 kg = 67.52047597 W.
TEST(BondPower, LabMillIsFlaggedOutsideValidity) {
  const lo::BondPower p = lo::bond_ball_mill_power(0.25, 0.30, 0.80, 0.025, 12.0);
  EXPECT_NEAR(p.power_W, 67.52047597, 1e-7);
  EXPECT_FALSE(p.within_validity);
  ASSERT_EQ(p.validity_notes.size(), 1u);
  EXPECT_NE(p.validity_notes[0].find("mill_diameter_m"), std::string::npos) << p.validity_notes[0];
}

TEST(BondPower, RejectsNonPhysicalInputNamingTheField) {
  try {
    lo::bond_ball_mill_power(4.0, 1.2, 0.75, 0.05, 1.0);
    FAIL() << "no error for Vp = 1.2";
  } catch (const liftopt::core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ball_fill_fraction"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(lo::bond_ball_mill_power(-1.0, 0.4, 0.75, 0.05, 1.0), liftopt::core::InputError);
}

// Morrell's closed form is the integral over the charge's radius of two rates (Morrell 1996, Part 2): the mass
// flux rho_c L v(r) dr raised from the toe's height to the shoulder's, and the kinetic energy flux
// 1/2 rho_c L v(r)^3 dr, with v(r) = 2 pi N r_m (r - z r_i) / (r_m - z r_i). Composite Simpson's rule on that
// integrand must reproduce both terms; a wrong power, sign or factor in the closed form cannot.
TEST(MorrellPower, ClosedFormIsTheIntegralOfItsFluxes) {
  const double r_m = 2.5, L = 1.0, N = 0.24, rho = 4680, g = 9.81;
  const double theta_T = deg_to_rad(231.8), theta_S = deg_to_rad(47.3), r_i = 1.3, z = 0.84;
  const lo::MorrellPower p = lo::morrell_power_for_shape(r_m, L, N, rho, theta_T, theta_S, r_i, z, g);
  const int n = 2000;  // even
  const double h = (r_m - r_i) / n;
  double potential = 0, kinetic = 0;
  for (int k = 0; k <= n; ++k) {
    const double r = r_i + k * h;
    const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    const double v = 2 * pi * N * r_m * (r - z * r_i) / (r_m - z * r_i);
    potential += w * rho * L * v * g * r * (std::sin(theta_S) - std::sin(theta_T));
    kinetic += w * 0.5 * rho * L * v * v * v;
  }
  potential *= h / 3;
  kinetic *= h / 3;
  EXPECT_NEAR(p.potential_W / potential, 1.0, 1e-10);
  EXPECT_NEAR(p.kinetic_W / kinetic, 1.0, 1e-10);
  EXPECT_DOUBLE_EQ(p.net_power_W, p.potential_W + p.kinetic_W);
}

// Morrell's fitted charge shape at J = 0.3 and 75 % of critical, by hand: phi_c = 0.35 (3.364 - 0.3) = 1.0724;
// theta_T = 2.5307 x 0.9796 x (1 - exp(-19.42 x 0.3224)) + pi/2 = 2.47907 x 0.998089 + pi/2 = 4.04514 rad
// (231.8 deg); theta_S = pi/2 - 2.47434 x (0.41668 - 0.11565) = 0.82594 rad (47.3 deg); z = 0.7^0.4532 = exp(0.4532 ln 0.7) = 0.85074.
// Above phi_c (0.35 (3.364 - 0.55) = 0.9849 at J = 0.55) the toe stays at pi/2 rather than the fit turning back.
TEST(MorrellPower, ChargeShapeFollowsMorrellsFit) {
  const lo::MorrellPower p = lo::morrell_charge_power(2.5, 1.0, 0.24, 0.75, 0.3, 4680);
  EXPECT_NEAR(p.toe_angle_rad, 4.04514, 1e-5);
  EXPECT_NEAR(p.shoulder_angle_rad, 0.82594, 1e-5);
  EXPECT_NEAR(p.z, 0.85074, 1e-5);
  EXPECT_GT(p.inner_radius_m, 0.0);
  EXPECT_LT(p.inner_radius_m, 2.5);
  EXPECT_DOUBLE_EQ(lo::morrell_charge_power(2.5, 1.0, 0.32, 0.99, 0.55, 4680).toe_angle_rad, pi / 2);
  EXPECT_GT(lo::morrell_charge_power(2.5, 1.0, 0.32, 0.98, 0.55, 4680).toe_angle_rad, pi / 2);
  EXPECT_THROW(lo::morrell_charge_power(2.5, 1.0, 0.24, 0.75, 0.7, 4680), liftopt::core::InputError);
  EXPECT_THROW(lo::morrell_charge_power(2.5, 1.0, 0.24, 1.1, 0.3, 4680), liftopt::core::InputError);
  // phi = 0.4 at J = 0.5: the fitted sector 2 pi J / (2 pi + theta_S - theta_T) is 1.03, no charge shape
  EXPECT_THROW(lo::morrell_charge_power(2.5, 1.0, 0.13, 0.4, 0.5, 4680), liftopt::core::InputError);
}

// Two independent fits to industrial ball mills must roughly agree where both hold: for a 5 m mill at 32 % bulk
// filling and 75 % of critical with 60 mm balls, Morrell's k x charge-motion power (k = 1.26, his lumped loss
// factor for industrial mills; his no-load power is left out) and Bond's pinion power (Rowland & Kjos). They
// come out at 398 kW and 375 kW per metre (ratio 1.06); the check asks for agreement within 25 %, the scatter
// of either fit against plant data.
TEST(MorrellPower, AgreesWithBondOnAnIndustrialMill) {
  const double D = 5.0, J = 0.32, phi = 0.75, rho_ball = 7800, voids = 0.4;
  const double N = phi * std::sqrt(2 * 9.81 / (D - 0.06)) / (2 * pi);  // rev/s
  const double rho_c = rho_ball * (1 - voids);
  const double ball_mass_kg = pi * D * D / 4 * 1.0 * J * rho_c;
  const lo::MorrellPower m = lo::morrell_charge_power(D / 2, 1.0, N, phi, J, rho_c);
  const lo::BondPower b = lo::bond_ball_mill_power(D, J, phi, 0.06, ball_mass_kg);
  const double ratio = 1.26 * m.net_power_W / b.power_W;
  EXPECT_GT(ratio, 0.8) << "Morrell net " << m.net_power_W << " W, Bond " << b.power_W << " W";
  EXPECT_LT(ratio, 1.25) << "Morrell net " << m.net_power_W << " W, Bond " << b.power_W << " W";
}
