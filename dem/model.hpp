#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

/// Materials and contact models of the DEM kernel (DESIGN.md section 3).
namespace liftopt::dem {

/// One material. The linear model reads kn/ks; Hertz-Mindlin reads youngs_modulus/poisson. All models read
/// density, restitution, friction and rolling_friction. The mixing rule: a pair's restitution, friction and
/// rolling friction are the smaller of the two materials' values (PFC's rule for friction, seed 000 table 4;
/// applied to all three), unless an Interaction row of the scene gives the pair's own value.
struct Material {
  std::string name;
  double density_kg_m3 = 2500;
  double kn_N_m = 1e5;              ///< linear model: normal stiffness (combined in series per pair)
  double ks_N_m = 1e5;              ///< linear model: shear stiffness (combined in series per pair)
  double youngs_modulus_Pa = 1e8;   ///< Hertz-Mindlin
  double poisson_ratio = 0.25;      ///< Hertz-Mindlin
  double restitution = 0.5;         ///< normal coefficient of restitution, 0 < e <= 1 (1 = no damping)
  double friction = 0.5;            ///< Coulomb sliding friction coefficient
  double rolling_friction = 0.0;    ///< constant directional torque coefficient mu_r (dimensionless)
};

/// One row of the interaction table: constants of the material pair (material_a, material_b), in either order,
/// that replace the mixing rule's for that pair only; a constant not given keeps the rule (Material above). The
/// linear model's kn_N_m/ks_N_m here are the pair's own stiffness, used as they are (not combined in series);
/// Hertz-Mindlin keeps E* and G* from the two materials.
struct Interaction {
  int material_a = 0, material_b = 0;
  std::optional<double> friction, restitution, rolling_friction;
  std::optional<double> kn_N_m, ks_N_m;
};

/// Linear spring-dashpot with Coulomb friction, PFC style (seed 000 table 4): per-material Kn, Ks combined in
/// series k = k1 k2 / (k1 + k2); viscous normal damping c = 2 sqrt(m* kn) (-ln e) / sqrt(ln^2 e + pi^2) (seed 003
/// eq 3 with seed 003 eq 4's m*); no tangential damping; the shear spring is incremental with a Coulomb cap.
struct Linear {
  static constexpr std::string_view name = "linear";
};

/// No-slip Hertz-Mindlin as in LIGGGHTS/EDEM (seed 003 eqs 1-4): E*, G*, R*, m*; Sn = 2 E* sqrt(R* d),
/// St = 8 G* sqrt(R* d); normal force 4/3 E* sqrt(R*) d^1.5; damping -2 sqrt(5/6) beta sqrt(S m*) v with
/// beta = ln e / sqrt(ln^2 e + pi^2); tangential spring history (force = -St * shear) with a Coulomb limit.
struct HertzMindlin {
  static constexpr std::string_view name = "hertz_mindlin";
};

/// The closed family of contact models. Add new models here.
using ContactModel = std::variant<Linear, HertzMindlin>;

/// The kinds of wall a ball can touch, in the order of RunRecord::torque_by_wall_N_m; the pair kind of a
/// contact with wall kind w is PairKind(w + 1).
enum class WallKind : int { shell = 0, lifter = 1, lid = 2, plane = 3 };
inline constexpr int wall_kind_count = 4;
inline constexpr std::array<std::string_view, wall_kind_count> wall_kind_names = {"shell", "lifter", "lid", "plane"};

/// What a contact is between.
enum class PairKind : int { ball_ball = 0, ball_shell = 1, ball_lifter = 2, ball_lid = 3, ball_plane = 4 };
inline constexpr int pair_kind_count = 5;
inline constexpr std::array<std::string_view, pair_kind_count> pair_kind_names = {
    "ball_ball", "ball_shell", "ball_lifter", "ball_lid", "ball_plane"};

/// How energy is dissipated in a contact.
enum class Mechanism : int { normal_damping = 0, tangential_damping = 1, sliding_friction = 2, rolling_friction = 3 };
inline constexpr int mechanism_count = 4;
inline constexpr std::array<std::string_view, mechanism_count> mechanism_names = {
    "normal_damping", "tangential_damping", "sliding_friction", "rolling_friction"};

/// Energy dissipated [J] (or a rate [W]) by mechanism x pair kind.
using DissipationTable = std::array<std::array<double, pair_kind_count>, mechanism_count>;

/// Shear modulus from E and nu (isotropic).
inline double shear_modulus_Pa(const Material& m) { return m.youngs_modulus_Pa / (2 * (1 + m.poisson_ratio)); }

/// Rayleigh time of a sphere of radius r made of m (seed 003 eq 6): pi r sqrt(rho/G) / (0.1631 nu + 0.8766).
double rayleigh_time_s(const Material& m, double radius_m);

}  // namespace liftopt::dem
