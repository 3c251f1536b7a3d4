// What a run records besides its sums: the collision log and histogram, the force reservoirs, snapshots and the
// time series.
#include <algorithm>
#include <cmath>

#include "dem/engine.hpp"

namespace liftopt::dem::kernel {

int Engine::wall_material(PairKind kind, int index) const {
  if (kind == PairKind::ball_plane) return scene_.planes[index].material;
  // a lifter's material is its row's (index: the lifter's global number)
  if (kind == PairKind::ball_lifter && index >= 0 && index < static_cast<int>(lifter_material_.size())) return lifter_material_[index];
  return mill_material_[static_cast<int>(kind) - 1];  // shell, lifter, lid
}

void Engine::finish_collision(const Collision& ended) {
  // its material pair: the collisions end in a fixed order (blocks in order), so the split is deterministic too
  Collision c = ended;
  const int a = material_of_input_[c.particle];
  const int b = c.kind == PairKind::ball_ball ? material_of_input_[c.other] : wall_material(c.kind, c.wall_index);
  c.material_a = static_cast<std::int16_t>(std::min(a, b)), c.material_b = static_cast<std::int16_t>(std::max(a, b));
  // the joint split's pair: sorted between two particles, the particle's material first against a wall
  const std::size_t joint_pair = static_cast<std::size_t>(c.kind == PairKind::ball_ball ? c.material_a * n_materials_ + c.material_b
                                                                                        : a * n_materials_ + b);
  const auto add = [](std::vector<std::uint64_t>& counts, int bin) {
    if (static_cast<int>(counts.size()) <= bin) counts.resize(bin + 1, 0);
    ++counts[bin];
  };
  EnergyHistogram& h = record_.collision_energy;
  const int kind = static_cast<int>(c.kind);
  int bin = 0;
  if (c.dissipated_J > h.lo_J)
    bin = static_cast<int>(std::floor(std::log10(c.dissipated_J / h.lo_J) * h.bins_per_decade));
  add(h.counts[kind], bin);
  add(h.counts_by_material_pair[static_cast<std::size_t>(c.material_a * n_materials_ + c.material_b)], bin);
  add(h.counts_by_kind_and_material_pair[kind][joint_pair], bin);
  auto& batches = record_.collision_energy_by_batch;
  while (static_cast<int>(batches.size()) <= current_batch_) {
    EnergyHistogram e;
    e.lo_J = h.lo_J, e.bins_per_decade = h.bins_per_decade;
    e.size_joint_split(n_materials_);
    batches.push_back(std::move(e));
  }
  EnergyHistogram& in_batch = batches[static_cast<std::size_t>(current_batch_)];
  add(in_batch.counts[kind], bin);
  add(in_batch.counts_by_kind_and_material_pair[kind][joint_pair], bin);
  if (!settings_.record_collisions) return;
  if (record_.collisions.size() < settings_.max_collision_records) {
    record_.collisions.push_back(c);
  } else {
    record_.collisions_truncated = true;
  }
}

// ---------------------------------------------------------------- probes
void Engine::offer_forces() {
  auto offer = [&](ForceSamples& fs, float fn, float ft) {
    const std::size_t cap = settings_.force_sample_capacity;
    if (cap == 0) return;
    ++fs.seen;
    if (fs.normal_N.size() < cap) {
      fs.normal_N.push_back(fn);
      fs.tangential_N.push_back(ft);
    } else {
      const std::uint64_t k = rng_.next() % fs.seen;  // reservoir sampling (Algorithm R)
      if (k < cap) fs.normal_N[k] = fn, fs.tangential_N[k] = ft;
    }
  };
  for (std::size_t k = 0; k < pair_state_.size(); ++k)
    if (pair_state_[k].touching) offer(record_.forces_ball_ball, std::abs(pair_state_[k].fn), std::sqrt(pair_state_[k].ft));
  for (const WallSlot& s : wall_slots_)
    if (s.kind != slot_free) offer(record_.forces_ball_wall, std::abs(s.fn), std::sqrt(s.ft));
}

void Engine::take_snapshot(std::vector<Snapshot>& into) {
  Snapshot snap;
  snap.time_s = window_time();
  snap.mill_angle_rad = mill_angle();
  snap.particles.resize(n_particles_);
  for (int s = 0; s < n_particles_; ++s) {
    const Pos& p = pos_m_[s];
    const Vel& v = vel_[s];
    const double since = abs_time() - last_contact_s_[s];
    ParticleState& q = snap.particles[input_index_[s]];
    q = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z), static_cast<float>(v.vx),
         static_cast<float>(v.vy), static_cast<float>(v.vz), static_cast<float>(v.wx), static_cast<float>(v.wy),
         static_cast<float>(v.wz), static_cast<float>(p.r),
         std::isfinite(since) ? static_cast<float>(std::max(0.0, since - dt_s_)) : std::numeric_limits<float>::infinity(),
         static_cast<std::int16_t>(material_[s]), since <= dt_s_ * 1.5};
  }
  into.push_back(std::move(snap));
}

void Engine::take_sample(const StepAcc& s) {
  if (settings_.record_time_series && sample_integrals_.time_s > 0) {
    Sample q;
    const double it = 1 / sample_integrals_.time_s;
    q.time_s = window_time();
    q.torque_N_m = sample_integrals_.torque_N_m_s * it;
    q.power_W = omega_rad_s_ * q.torque_N_m;
    q.power_work_W = sample_integrals_.wall_work_J * it;
    q.kinetic_energy_J = s.kinetic_translational_J + s.kinetic_rotational_J;
    q.rotational_energy_J = s.kinetic_rotational_J;
    q.potential_energy_J = s.pe;
    q.dissipation_W = sample_integrals_.dissipated_J * it;
    q.contacts_ball_ball = s.contacts_ball_ball;
    q.contacts_ball_wall = s.contacts_ball_wall;
    q.collisions_begun = static_cast<int>(sample_integrals_.collisions_begun);
    q.x_cm_m = s.mx / record_.charge_mass_kg;
    q.y_cm_m = s.my / record_.charge_mass_kg;
    record_.samples.push_back(q);
  }
  offer_forces();
  if (settings_.snapshot_every_samples > 0 && samples_taken_ % settings_.snapshot_every_samples == 0) take_snapshot(record_.snapshots);
  ++samples_taken_;
  sample_integrals_ = Integrals{};
}

}  // namespace liftopt::dem::kernel
