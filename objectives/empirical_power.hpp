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

}  // namespace liftopt::objectives
