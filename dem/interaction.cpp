// The interaction table of a scene: the row of a material pair, its checks, and the constants a pair ends up with.
#include "dem/interaction.hpp"

#include <algorithm>

#include "dem/contact/law.hpp"

namespace liftopt::dem {

const Interaction* Scene::interaction(int a, int b) const {
  for (const Interaction& row : interactions)
    if ((row.material_a == a && row.material_b == b) || (row.material_a == b && row.material_b == a)) return &row;
  return nullptr;
}

PairProperties pair_properties(const Scene& scene, int a, int b) {
  const Material &ma = scene.materials.at(a), &mb = scene.materials.at(b);
  const Interaction* row = scene.interaction(a, b);
  PairProperties p;
  p.material_a = a, p.material_b = b;
  p.friction_from_table = row && row->friction;
  p.restitution_from_table = row && row->restitution;
  p.rolling_friction_from_table = row && row->rolling_friction;
  p.restitution = p.restitution_from_table ? *row->restitution : std::min(ma.restitution, mb.restitution);
  const bool linear = std::holds_alternative<Linear>(scene.contact);
  const kernel::PairConst c = linear ? kernel::pair_constants<kernel::LinearSpringDashpot>(ma, mb, row)
                                     : kernel::pair_constants<kernel::HertzMindlinModel>(ma, mb, row);
  p.friction = c.mu;
  p.rolling_friction = c.mur;
  if (linear) {
    p.kn_N_m = c.model[0], p.ks_N_m = c.model[1];
    p.kn_from_table = row && row->kn_N_m;
    p.ks_from_table = row && row->ks_N_m;
  } else {
    p.effective_youngs_modulus_Pa = c.model[0], p.effective_shear_modulus_Pa = c.model[1];
  }
  return p;
}

std::vector<std::string> interaction_problems(const Scene& scene) {
  std::vector<std::string> p;
  const int nm = static_cast<int>(scene.materials.size());
  for (std::size_t i = 0; i < scene.interactions.size(); ++i) {
    const Interaction& row = scene.interactions[i];
    const std::string at = "interactions[" + std::to_string(i) + "]: ";
    if (row.material_a < 0 || row.material_a >= nm || row.material_b < 0 || row.material_b >= nm) {
      p.push_back(at + "material index out of range");
      continue;
    }
    for (std::size_t j = 0; j < i; ++j) {
      const Interaction& o = scene.interactions[j];
      if ((o.material_a == row.material_a && o.material_b == row.material_b) ||
          (o.material_a == row.material_b && o.material_b == row.material_a))
        p.push_back(at + "the material pair is also interactions[" + std::to_string(j) + "]");
    }
    if (row.restitution && !(*row.restitution > 0 && *row.restitution <= 1)) p.push_back(at + "restitution must be in (0, 1]");
    if (row.friction && !(*row.friction >= 0)) p.push_back(at + "friction must be >= 0");
    if (row.rolling_friction && !(*row.rolling_friction >= 0)) p.push_back(at + "rolling_friction must be >= 0");
    if ((row.kn_N_m && !(*row.kn_N_m > 0)) || (row.ks_N_m && !(*row.ks_N_m > 0))) p.push_back(at + "kn_N_m and ks_N_m must be > 0");
  }
  return p;
}

}  // namespace liftopt::dem
