#pragma once
#include <string>
#include <vector>

#include "dem/scene.hpp"

/// The constants a material pair's contacts use: the interaction table's row where the scene has one, else the
/// mixing rule (dem/model.hpp), as the engine builds them; for reports.
namespace liftopt::dem {

struct PairProperties {
  int material_a = 0, material_b = 0;
  double friction = 0, restitution = 0, rolling_friction = 0;
  bool friction_from_table = false, restitution_from_table = false, rolling_friction_from_table = false;
  /// Linear model: the pair's stiffnesses (the two materials' in series, or the table's).
  double kn_N_m = 0, ks_N_m = 0;
  bool kn_from_table = false, ks_from_table = false;
  /// Hertz-Mindlin: the effective moduli E* and G* of the pair (seed 003 eqs 1-2).
  double effective_youngs_modulus_Pa = 0, effective_shear_modulus_Pa = 0;
};

/// The constants the run uses for contacts between materials a and b of `scene` (indices into its materials).
PairProperties pair_properties(const Scene& scene, int a, int b);

/// Problems with the scene's interaction rows: material indices, a pair given twice, values out of range.
std::vector<std::string> interaction_problems(const Scene& scene);

}  // namespace liftopt::dem
