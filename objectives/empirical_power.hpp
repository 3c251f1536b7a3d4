#pragma once
#include <string>
#include <string_view>
#include <vector>

/// Empirical mill-power formulas printed beside the DEM power (DESIGN.md section 4). They are ESTIMATES for
/// comparison and sanity checks, never substitutes for the DEM: none of them sees the lifters (seed 002,
/// introduction), and Bond's is a fit to industrial mills. SI in, W out.
namespace liftopt::objectives {

/// Central angle Theta (rad) of a circular-segment charge holding `fill_fraction` of the mill cross-section:
/// the root of (Theta - sin Theta) / (2 pi) = fill_fraction. Throws core::InputError outside (0, 1).
double charge_angle_rad(double fill_fraction);

/// Distance (m) from the mill axis to the centroid of that segment charge:
/// r_u = 4 R sin^3(Theta/2) / (3 (Theta - sin Theta)) = 2 R sin^3(Theta/2) / (3 pi fill_fraction).
double charge_centroid_radius_m(double mill_radius_m, double fill_fraction);

/// Seed 002 eq 1, net power at low (cascading) speed: N_e = m g r n sin^3(Theta/2) sin(beta) / (45 phi), with
/// n in rpm (converted here from speed_rad_s). m: charge mass; r: mill inner radius; Theta: charge angle
/// (central angle of the segment); beta: angle between the vertical and the line from the axis to the charge
/// centroid (for a flat surface, the surface incline); phi: fill fraction. It is the gravity torque
/// m g r_u sin(beta) of a segment charge times omega when phi = (Theta - sin Theta) / (2 pi).
double low_speed_power_W(double charge_mass_kg, double mill_radius_m, double speed_rad_s, double charge_angle_rad,
                         double centroid_angle_rad, double fill_fraction, double gravity_m_s2 = 9.81);

/// Seed 004 eqs 11-12, torque-arm power: P = 2 pi N T with T = M_b g r_g sin(alpha) (the paper writes
/// T = M_b r_g sin alpha with M_b read as a weight; g makes it a torque). r_g: axis to charge centroid;
/// alpha: angle of repose of the charge; N in rev/s (here speed_rad_s = 2 pi N).
double torque_arm_power_W(double ball_mass_kg, double centroid_radius_m, double repose_angle_rad, double speed_rad_s,
                          double gravity_m_s2 = 9.81);

/// Discharge arrangement in Bond's ball-mill power (Rowland & Kjos multipliers on the wet-overflow figure).
enum class BondMillType { wet_overflow, wet_grate, dry_grate };

/// Short stable name (`wet_overflow`, `wet_grate`, `dry_grate`).
std::string_view bond_mill_type_name(BondMillType type);

/// Bond's ball-mill power with its validity verdict.
struct BondPower {
  double specific_power_W_per_kg = 0;  ///< kW per tonne of balls, which is W per kg
  double power_W = 0;                  ///< at the mill pinion, for the ball mass given
  bool within_validity = false;        ///< all inputs inside the envelope of the industrial data behind the fit
  std::vector<std::string> validity_notes;  ///< which input is outside the envelope, with its value
};

/// Bond's ball-mill power in the metric form of Rowland & Kjos ("Rod and ball mills", in Mular & Bhappu,
/// Mineral Processing Plant Design, SME 1980; also Rowland, "Bond's method for selection of ball mills", in
/// Kawatra, Advances in Comminution, SME 2006):
///   kWb = 4.879 D^0.3 (3.2 - 3 Vp) Cs (1 - 0.1 / 2^(9 - 10 Cs)) + Ss   [kW per tonne of balls]
///   Ss  = 1.102 (B - 12.5 D) / 50.8 for D > 3.3 m, else 0              (B ball size in mm, D in m)
/// for wet overflow mills, times 1.16 for wet grate discharge and 1.08 for dry grate discharge. D: mill
/// diameter inside the liners (m); Vp: fraction of the mill volume filled by the ball charge (with its voids);
/// Cs: fraction of critical speed. The value is always returned; `within_validity` is false outside
/// D 0.9-6 m, Vp 0.2-0.5, Cs 0.5-0.9 (a lab mill of 0.25 m is far outside). Throws core::InputError on
/// non-physical input (non-positive sizes, Vp outside (0, 1), Cs outside (0, 1.2)).
BondPower bond_ball_mill_power(double mill_diameter_m, double ball_fill_fraction, double speed_fraction,
                               double ball_diameter_m, double ball_charge_mass_kg,
                               BondMillType type = BondMillType::wet_overflow);

/// Morrell's C-model of the power drawn by the charge of a tumbling mill's cylindrical section (S. Morrell, "Power
/// draw of wet tumbling mills and its relationship to charge dynamics, Part 2: an empirical approach to modelling
/// of mill power draw", Trans. Inst. Min. Metall. C 105 (1996) C54-C62; also Napier-Munn, Morrell, Morrison &
/// Kojovic, Mineral Comminution Circuits, JKMRC 1996, ch. 6). The charge is a continuum turning between the toe
/// and shoulder angles with a tangential speed that falls linearly from the shell's to zero at radius z r_i; the
/// power is the rate of raising it from toe to shoulder plus the rate of giving it kinetic energy:
///   P = pi g L N r_m / (3 (r_m - z r_i)) [2 r_m^3 - 3 z r_m^2 r_i + r_i^3 (3 z - 2)] rho_c (sin theta_S - sin theta_T)
///     + L rho_c (N r_m pi / (r_m - z r_i))^3 [(r_m - z r_i)^4 - r_i^4 (z - 1)^4],
/// with Morrell's fitted charge shape: z = (1 - J)^0.4532; theta_T = 2.5307 (1.2796 - J) (1 - exp(-19.42 (phi_c -
/// phi))) + pi/2, phi_c = max(phi, 0.35 (3.364 - J)); theta_S = pi/2 - (theta_T - pi/2) [(0.3386 + 0.1041 phi) +
/// (1.54 - 2.5673 phi) J]; r_i = r_m sqrt(1 - 2 pi beta J / (2 pi + theta_S - theta_T)), beta = t_c / (t_f + t_c),
/// t_c = (2 pi - theta_T + theta_S) / (2 pi N / 2), t_f = sqrt(2 rbar (sin theta_S - sin theta_T) / g),
/// rbar = r_m / 2 (1 + sqrt(1 - 2 pi J / (2 pi + theta_S - theta_T))). The slurry-pool term of wet overflow mills
/// is left out: liftopt's charge is dry. The fitted constants were checked against a public reimplementation,
/// not against the paper itself (docs/references.md). Morrell's gross power is a no-load power plus k = 1.26
/// times this; the DEM's net power is compared with this net figure. SI in, W out.
struct MorrellPower {
  double net_power_W = 0;           ///< the charge-motion power above
  double potential_W = 0, kinetic_W = 0;  ///< its two terms
  double toe_angle_rad = 0, shoulder_angle_rad = 0;  ///< from the horizontal through the axis, as Morrell's
  double inner_radius_m = 0;        ///< r_i, the inner surface of the charge
  double z = 0;                     ///< the radius of zero speed over r_i
};

/// Morrell's C-model for a mill of inside radius `mill_radius_m` (inside the liners), length `length_m`, turning at
/// `speed_rev_s` (fraction of critical `speed_fraction`), with a charge of bulk fill fraction `bulk_fill` (J, voids
/// included) and bulk density `charge_density_kg_m3` (rho_c: ball density x (1 - voidage) for balls alone).
/// Throws core::InputError outside J in (0, 0.6), phi in (0, 1), or non-positive sizes.
MorrellPower morrell_charge_power(double mill_radius_m, double length_m, double speed_rev_s, double speed_fraction,
                                  double bulk_fill, double charge_density_kg_m3, double gravity_m_s2 = 9.81);

/// The closed form of the power above for a given charge shape (theta_T, theta_S, r_i, z), before the fitted
/// relations: exposed for the test that checks it against the integral it comes from.
MorrellPower morrell_power_for_shape(double mill_radius_m, double length_m, double speed_rev_s, double charge_density_kg_m3,
                                     double toe_angle_rad, double shoulder_angle_rad, double inner_radius_m, double z,
                                     double gravity_m_s2 = 9.81);

}  // namespace liftopt::objectives
