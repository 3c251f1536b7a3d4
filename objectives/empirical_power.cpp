#include "objectives/empirical_power.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"

namespace liftopt::objectives {
namespace {

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

void require(bool ok, const std::string& what, double got, const std::string& allowed) {
  if (!ok) throw core::InputError(what + " must be " + allowed + " (got " + num(got) + ")");
}

}  // namespace

double charge_angle_rad(double fill_fraction) {
  require(fill_fraction > 0 && fill_fraction < 1, "fill_fraction", fill_fraction, "in (0, 1)");
  // (Theta - sin Theta) / (2 pi) rises monotonically from 0 to 1 over Theta in [0, 2 pi]: bisection is exact
  // to the last bit in ~60 halvings and cannot fail.
  double lo = 0, hi = 2 * core::pi;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((mid - std::sin(mid)) / (2 * core::pi) < fill_fraction ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double charge_centroid_radius_m(double mill_radius_m, double fill_fraction) {
  require(mill_radius_m > 0, "mill_radius_m", mill_radius_m, "> 0");
  const double theta = charge_angle_rad(fill_fraction);
  return 4 * mill_radius_m * std::pow(std::sin(theta / 2), 3) / (3 * (theta - std::sin(theta)));
}

double low_speed_power_W(double charge_mass_kg, double mill_radius_m, double speed_rad_s, double charge_angle,
                         double centroid_angle_rad, double fill_fraction, double gravity_m_s2) {
  require(charge_mass_kg >= 0, "charge_mass_kg", charge_mass_kg, ">= 0");
  require(mill_radius_m > 0, "mill_radius_m", mill_radius_m, "> 0");
  require(charge_angle > 0 && charge_angle < 2 * core::pi, "charge_angle_rad", charge_angle, "in (0, 2 pi)");
  require(fill_fraction > 0 && fill_fraction < 1, "fill_fraction", fill_fraction, "in (0, 1)");
  const double n_rpm = core::rad_s_to_rpm(speed_rad_s);
  // Seed 002 eq 1 as printed; the 45 is 180/4 and absorbs 2 pi / 60 and the segment-centroid factor.
  return charge_mass_kg * gravity_m_s2 * mill_radius_m * n_rpm * std::pow(std::sin(charge_angle / 2), 3) *
         std::sin(centroid_angle_rad) / (45 * fill_fraction);
}

double torque_arm_power_W(double ball_mass_kg, double centroid_radius_m, double repose_angle_rad, double speed_rad_s,
                          double gravity_m_s2) {
  require(ball_mass_kg >= 0, "ball_mass_kg", ball_mass_kg, ">= 0");
  require(centroid_radius_m >= 0, "centroid_radius_m", centroid_radius_m, ">= 0");
  const double torque_N_m = ball_mass_kg * gravity_m_s2 * centroid_radius_m * std::sin(repose_angle_rad);  // eq 12
  const double revs_per_s = speed_rad_s / (2 * core::pi);
  return 2 * core::pi * torque_N_m * revs_per_s;  // eq 11
}

std::string_view bond_mill_type_name(BondMillType type) {
  switch (type) {
    case BondMillType::wet_overflow: return "wet_overflow";
    case BondMillType::wet_grate: return "wet_grate";
    case BondMillType::dry_grate: return "dry_grate";
  }
  return "unknown";
}

BondPower bond_ball_mill_power(double D, double Vp, double Cs, double ball_diameter_m, double ball_charge_mass_kg,
                               BondMillType type) {
  require(D > 0, "mill_diameter_m", D, "> 0");
  require(Vp > 0 && Vp < 1, "ball_fill_fraction", Vp, "in (0, 1)");
  require(Cs > 0 && Cs < 1.2, "speed_fraction", Cs, "in (0, 1.2)");
  require(ball_diameter_m > 0, "ball_diameter_m", ball_diameter_m, "> 0");
  require(ball_charge_mass_kg >= 0, "ball_charge_mass_kg", ball_charge_mass_kg, ">= 0");
  const double B_mm = ball_diameter_m * 1000;
  const double ball_size_term = D > 3.3 ? 1.102 * (B_mm - 12.5 * D) / 50.8 : 0.0;
  const double kW_per_t = 4.879 * std::pow(D, 0.3) * (3.2 - 3 * Vp) * Cs * (1 - 0.1 / std::pow(2.0, 9 - 10 * Cs)) +
                          ball_size_term;
  const double factor = type == BondMillType::wet_grate ? 1.16 : type == BondMillType::dry_grate ? 1.08 : 1.0;
  BondPower out;
  out.specific_power_W_per_kg = factor * kW_per_t;  // kW/t = W/kg
  out.power_W = out.specific_power_W_per_kg * ball_charge_mass_kg;
  auto outside = [&](double v, double lo, double hi, const std::string& what) {
    if (v < lo || v > hi) out.validity_notes.push_back(what + " = " + num(v) + " outside Bond's range [" + num(lo) + ", " + num(hi) + "]");
  };
  outside(D, 0.9, 6.0, "mill_diameter_m");
  outside(Vp, 0.2, 0.5, "ball_fill_fraction");
  outside(Cs, 0.5, 0.9, "speed_fraction");
  out.within_validity = out.validity_notes.empty();
  return out;
}

MorrellPower morrell_power_for_shape(double r_m, double L, double N, double rho_c, double theta_T, double theta_S,
                                     double r_i, double z, double g) {
  require(r_m > 0, "mill_radius_m", r_m, "> 0");
  require(L > 0, "length_m", L, "> 0");
  require(r_i >= 0 && r_i < r_m, "inner_radius_m", r_i, "in [0, mill_radius_m)");
  MorrellPower out;
  out.toe_angle_rad = theta_T;
  out.shoulder_angle_rad = theta_S;
  out.inner_radius_m = r_i;
  out.z = z;
  const double a = r_m - z * r_i;  // the speed at radius r is 2 pi N r_m (r - z r_i) / a
  out.potential_W = core::pi * g * L * N * r_m / (3 * a) *
                    (2 * std::pow(r_m, 3) - 3 * z * r_m * r_m * r_i + std::pow(r_i, 3) * (3 * z - 2)) * rho_c *
                    (std::sin(theta_S) - std::sin(theta_T));
  out.kinetic_W = L * rho_c * std::pow(N * r_m * core::pi / a, 3) * (std::pow(a, 4) - std::pow(r_i, 4) * std::pow(z - 1, 4));
  out.net_power_W = out.potential_W + out.kinetic_W;
  return out;
}

MorrellPower morrell_charge_power(double r_m, double L, double N, double phi, double J, double rho_c, double g) {
  require(J > 0 && J < 0.6, "bulk_fill", J, "in (0, 0.6)");
  require(phi > 0 && phi < 1, "speed_fraction", phi, "in (0, 1)");
  require(N > 0, "speed_rev_s", N, "> 0");
  require(rho_c > 0, "charge_density_kg_m3", rho_c, "> 0");
  const double half_pi = core::pi / 2;
  // Past phi_c the toe stays at 9 o'clock (theta_T = pi/2) instead of the fit turning back.
  const double phi_c = std::max(phi, 0.35 * (3.364 - J));
  const double theta_T = 2.5307 * (1.2796 - J) * (1 - std::exp(-19.42 * (phi_c - phi))) + half_pi;
  const double theta_S = half_pi - (theta_T - half_pi) * ((0.3386 + 0.1041 * phi) + (1.54 - 2.5673 * phi) * J);
  const double sector = 2 * core::pi * J / (2 * core::pi + theta_S - theta_T);
  // a slow, full mill: the fitted toe and shoulder leave no charge shape (the charge's sector exceeds the mill)
  require(sector < 1, "the fitted charge sector 2 pi J / (2 pi + theta_S - theta_T)", sector, "< 1 (a slower or fuller mill than Morrell's fit covers)");
  const double r_bar = r_m / 2 * (1 + std::sqrt(1 - sector));
  const double t_c = (2 * core::pi - theta_T + theta_S) / (2 * core::pi * N / 2);
  const double t_f = std::sqrt(2 * r_bar * (std::sin(theta_S) - std::sin(theta_T)) / g);
  const double beta = t_c / (t_f + t_c);
  const double r_i = r_m * std::sqrt(1 - beta * sector);
  return morrell_power_for_shape(r_m, L, N, rho_c, theta_T, theta_S, r_i, std::pow(1 - J, 0.4532), g);
}

}  // namespace liftopt::objectives
