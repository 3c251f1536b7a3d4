#pragma once
#include <algorithm>
#include <type_traits>

#include "dem/contact/batch.hpp"
#include "dem/contact/hertz_mindlin.hpp"
#include "dem/contact/linear_spring_dashpot.hpp"

/// The contact law over a batch, for each contact model with and without rolling friction (contact/law.cpp).
namespace liftopt::dem::kernel {

void law_hertz_roll(double* v, int n, double dt);
void law_hertz(double* v, int n, double dt);
void law_linear_roll(double* v, int n, double dt);
void law_linear(double* v, int n, double dt);

/// Runs the law of Model over contacts [0, n) of b: forces, torques, dissipation, updated shear springs.
template <class Model, bool Roll>
inline void contact_law(ContactBatch& b, int n, double dt) {
  if (n == 0) return;
  if constexpr (std::is_same_v<Model, HertzMindlinModel>) {
    Roll ? law_hertz_roll(b.v, n, dt) : law_hertz(b.v, n, dt);
  } else {
    static_assert(std::is_same_v<Model, LinearSpringDashpot>, "add the model's functions to contact/law.cpp");
    Roll ? law_linear_roll(b.v, n, dt) : law_linear(b.v, n, dt);
  }
}

/// The constants of the material pair (a, b) for Model: friction, rolling friction and restitution are the
/// smaller of the two materials' values (the mixing rule, dem/model.hpp) unless `row`, the pair's row of the
/// interaction table, gives them; a row's kn_N_m/ks_N_m replace the linear model's series stiffnesses.
template <class Model>
PairConst pair_constants(const Material& a, const Material& b, const Interaction* row = nullptr) {
  PairConst c;
  c.mu = row && row->friction ? *row->friction : std::min(a.friction, b.friction);
  c.mur = row && row->rolling_friction ? *row->rolling_friction : std::min(a.rolling_friction, b.rolling_friction);
  const double e = row && row->restitution ? *row->restitution : std::min(a.restitution, b.restitution);
  Model::pair_constants(a, b, e, c.model);
  if constexpr (std::is_same_v<Model, LinearSpringDashpot>) {
    if (row && row->kn_N_m) c.model[0] = *row->kn_N_m;
    if (row && row->ks_N_m) c.model[1] = *row->ks_N_m;
  }
  return c;
}

}  // namespace liftopt::dem::kernel
