// The engine's set-up: particles, materials, walls, buffers; and the run error with the state it happened in.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

#include "core/error.hpp"
#include "core/text.hpp"
#include "dem/engine.hpp"

namespace liftopt::dem::kernel {

std::string fmt_g(double x) { return core::format_general(x, 4); }

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::uint64_t work_clock() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

void Engine::profile_threads_total(bool start) {
  prof_.total_cpu_s.resize(threads_, 0.0);
  auto read = [&](int t) {
    const double c = thread_cpu_s();
    prof_.total_cpu_s[t] += start ? -c : c;
  };
  if (threads_ == 1) {
    read(0);
  } else {
#pragma omp parallel num_threads(threads_)
    read(omp_get_thread_num());
  }
}

Engine::Engine(const Scene& scene, const Settings& settings, std::vector<Particle> parts, double dt, std::uint64_t seed)
    : scene_(scene), settings_(settings), dt_s_(dt), rng_{seed ^ 0x5DEECE66Dull} {
  n_particles_ = static_cast<int>(parts.size());
  n_materials_ = static_cast<int>(scene.materials.size());
  threads_ = settings.threads > 0 ? settings.threads
                                  : (n_particles_ < settings.auto_threads_min_particles ? 1 : std::max(1, omp_get_max_threads()));
  // Each thread owns a fixed range of pairs: OpenMP must not hand out fewer threads than asked for, or the
  // ranges of the missing ones would be skipped.
  omp_set_dynamic(0);
  if (threads_ > 1 && omp_get_thread_limit() < threads_) threads_ = omp_get_thread_limit();
  hertz_ = std::holds_alternative<HertzMindlin>(scene.contact);
  pair_const_.resize(static_cast<std::size_t>(n_materials_ * n_materials_));
  bool any_mur = false;
  for (int a = 0; a < n_materials_; ++a)
    for (int b = 0; b < n_materials_; ++b) {
      const Material &ma = scene.materials[a], &mb = scene.materials[b];
      pair_const_[a * n_materials_ + b] = hertz_ ? pair_constants<HertzMindlinModel>(ma, mb, scene.interaction(a, b))
                                        : pair_constants<LinearSpringDashpot>(ma, mb, scene.interaction(a, b));
      any_mur = any_mur || pair_const_[a * n_materials_ + b].mur > 0;
    }
  rolling_friction_ = scene.rolling_friction && any_mur;
  if (scene.mill) {
    wall_query_ = std::make_unique<geometry::WallQuery>(scene.mill->geometry);
    shell_radius_m_ = scene.mill->geometry.radius_m();
    mill_length_m_ = scene.mill->geometry.length_m;
    n_lifters_ = scene.mill->geometry.lifter_count();
    // the material of each lifter by its global number (its row's)
    lifter_material_.clear();
    for (std::size_t r = 0; r < scene.mill->geometry.lifter_rows.size(); ++r)
      lifter_material_.insert(lifter_material_.end(), std::max(0, scene.mill->geometry.lifter_rows[r].count),
                              scene.mill->row_material(r));
    mill_material_[0] = scene.mill->shell_material;
    mill_material_[1] = scene.mill->lifter_material;
    mill_material_[2] = scene.mill->lid_material;
    if (scene.mill->geometry.periodic_axial) {
      periodic_ = true;
      period_length_m_ = mill_length_m_;
      period_z0_m_ = 0;
    }
  } else if (scene.periodic_length_m) {
    periodic_ = true;
    period_length_m_ = *scene.periodic_length_m;
    period_z0_m_ = 0;
  }
  pos_m_.resize(n_particles_);
  vel_.resize(n_particles_);
  mass_kg_.resize(n_particles_);
  inv_mass_per_kg_.resize(n_particles_);
  inv_inertia_per_kg_m2_.resize(n_particles_);
  wall_budget_.assign(n_particles_, WallBudget{0, 0, 0, -1.0, 0, 0, 0, -1.0, 0});
  last_contact_s_.assign(n_particles_, -std::numeric_limits<double>::infinity());
  material_.resize(n_particles_);
  input_index_.resize(n_particles_);
  pos_at_rebuild_m_.resize(n_particles_);
  WallSlot free_slot{};
  free_slot.kind = slot_free;
  wall_slots_.assign(static_cast<std::size_t>(n_particles_) * wall_slots, free_slot);
  wall_slots_used_.assign(n_particles_, 0);
  radius_min_m_ = std::numeric_limits<double>::infinity();
  radius_max_m_ = 0;
  double mass_total = 0;
  for (int i = 0; i < n_particles_; ++i) {
    const Particle& p = parts[i];
    const double rho = scene.materials[p.material].density_kg_m3;
    const double m = rho * 4.0 / 3.0 * core::pi * p.radius_m * p.radius_m * p.radius_m;
    pos_m_[i] = {p.position_m.x(), p.position_m.y(), p.position_m.z(), p.radius_m};
    vel_[i] = {p.velocity_m_s.x(), p.velocity_m_s.y(), p.velocity_m_s.z(), p.angular_velocity_rad_s.x(),
               p.angular_velocity_rad_s.y(), p.angular_velocity_rad_s.z()};
    mass_kg_[i] = m;
    inv_mass_per_kg_[i] = 1 / m;
    inv_inertia_per_kg_m2_[i] = 1 / (0.4 * m * p.radius_m * p.radius_m);
    material_[i] = p.material;
    input_index_[i] = i;
    radius_min_m_ = std::min(radius_min_m_, p.radius_m);
    radius_max_m_ = std::max(radius_max_m_, p.radius_m);
    mass_total += m;
  }
  material_of_input_ = material_;  // input order until the first sort
  record_.collision_energy.size_joint_split(n_materials_);
  record_.collision_energy.counts_by_material_pair.resize(static_cast<std::size_t>(n_materials_ * n_materials_));
  if (n_particles_ == 0) radius_min_m_ = radius_max_m_ = 0;
  record_.charge_mass_kg = mass_total;
  skin_m_ = (periodic_ ? settings.periodic_skin_fraction : settings.skin_fraction) * radius_min_m_;
  if (periodic_ && period_length_m_ < 2 * (2 * radius_max_m_ + skin_m_))
    throw core::InputError("periodic axial length " + fmt_g(period_length_m_) + " m is shorter than twice the interaction range " +
                           fmt_g(2 * (2 * radius_max_m_ + skin_m_)) + " m (2 x (largest diameter + skin)); use a longer slice");
  vel_full_step_ = vel_;
  blocks_ = std::clamp(n_particles_ / std::max(1, settings.particles_per_block), 1, max_blocks);
  // A thread takes whole blocks, so threads beyond the block count would only wait at every barrier (two
  // threads on a one-block charge ran 20 % slower than one); the figures are the same either way.
  threads_ = std::min(threads_, blocks_);
  force_.assign(n_particles_ + threads_, FT{});
  touched_.assign(n_particles_ + threads_, 0);
  block_acc_.resize(blocks_);
  cross_.resize(blocks_);
  cross_by_target_.resize(blocks_);
  cross_begin_.assign(blocks_, {});
  cross_count_.assign(blocks_, 0);
  wall_todo_.resize(n_particles_);
  near_count_.assign(blocks_, 0);
  block_begin_.assign(blocks_ + 1, 0);
  block_first_source_.assign(blocks_, 0);
  thread_block_.assign(threads_ + 1, 0);
  thread_block_update_.assign(threads_ + 1, 0);
  block_force_ticks_.assign(blocks_, 0);
  block_update_ticks_.assign(blocks_, 0);
  profile_ = settings.profile_threads;
  if (profile_) {
    prof_.forces_cpu_s.assign(threads_, 0.0);
    prof_.update_cpu_s.assign(threads_, 0.0);
    prof_.search_cpu_s.assign(threads_, 0.0);
  }
  near_skin_m_ = settings.near_skin_fraction * skin_m_;
  for (int t = 0; t < threads_; ++t) thread_batch_.push_back(std::make_unique<ThreadBatch>());
  lifter_force_time_integral_N_s_.assign(n_lifters_, 0.0);
  lifter_force_batch_N_s_.assign(n_lifters_, 0.0);
  lifter_peak_force_N_.assign(n_lifters_, 0.0);
  lifter_dissipated_J_.assign(n_lifters_, 0.0);
}

void Engine::fail(const std::string& cause, int particle, const std::string& fix) const {
  std::ostringstream s;
  s << "DEM run failed: " << cause << " at t = " << fmt_g(dt_s_ * static_cast<double>(step_)) << " s (step " << step_;
  if (particle >= 0) {
    const Pos& p = pos_m_[particle];
    s << ", particle " << input_index_[particle] << " of radius " << fmt_g(p.r) << " m at (" << fmt_g(p.x) << ", " << fmt_g(p.y)
      << ", " << fmt_g(p.z) << ") m";
  }
  s << ", time step " << fmt_g(dt_s_) << " s). Likely fix: " << fix;
  throw core::RunError(s.str());
}

}  // namespace liftopt::dem::kernel
