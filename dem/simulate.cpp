// The DEM kernel: leapfrog (central-difference, seed 001 eqs 4-5) integration of polydisperse spheres with a
// Verlet neighbour list over a cell grid, linear or Hertz-Mindlin contacts, and walls from the geometry layer's
// rotating-frame query. Layout: small AoS bundles (position+radius, velocity+spin) sorted by cell at every list
// rebuild, a half neighbour list in CSR form with the per-pair history beside it, the contact law run on
// structure-of-arrays batches of contacts (gathered and scattered by index), every sum over fixed blocks of
// particles in a fixed order, so that the thread count changes no result.
//
// The parts: engine.hpp (the state), engine.cpp (set-up), neighbours.cpp (cells, sort, pair list, blocks),
// pair_contacts.cpp and wall_contacts.cpp (contacts into the blocks' sums), contact/ (the batched law, one
// header per contact model), integrate.cpp (the particle update), measure.cpp (probes, collision log), and here
// the step, the phases of a run and the entry points.
#include "dem/simulate.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "dem/engine.hpp"

namespace liftopt::dem {
namespace kernel {

// ---------------------------------------------------------------- one step
void Engine::step() {
  double c_begin = 0;
  if (profile_) {
    c_begin = thread_cpu_s();
    if (prof_last_step_end_s_ >= 0) prof_.between_steps_cpu_s += c_begin - prof_last_step_end_s_;
    prof_rebuild_cpu_s_ = 0;
  }
  if (rebuild_due_) rebuild();
  // the positions the near list is built at: copied block by block in the update pass, before the update moves them
  const bool near_copy = near_rebuild_due_;
  if (near_copy && pos_at_near_build_m_.size() != pos_m_.size()) pos_at_near_build_m_.resize(pos_m_.size());
  const double theta = mill_angle();
  cos_mill_angle_ = std::cos(theta), sin_mill_angle_ = std::sin(theta);
  cos_step_angle_minus_1_ = std::cos(omega_rad_s_ * dt_s_) - 1, sin_step_angle_ = std::sin(omega_rad_s_ * dt_s_);
  const int T = threads_;
  const double dt = dt_s_;
  const Vec3 g = scene_.gravity_m_s2;
  const double now = abs_time();
  // Each pass's work per block, for balancing the threads at the next rebuild (only where there are threads to
  // balance): the least over the list's steps.
  const bool tick = T > 1;
  auto least = [](std::uint64_t& into, std::uint64_t ticks) { into = into == 0 ? ticks : std::min(into, ticks); };
  // the step's work for thread t of T, over its blocks; on one thread it is called directly (no parallel region,
  // whose set-up costs about a microsecond a step), and the barrier inside then acts on a team of one
  auto work = [&](int t) {
    const double c0 = profile_ ? thread_cpu_s() : 0;
    ThreadBatch& tb = *thread_batch_[t];
    std::uint64_t k0 = tick ? work_clock() : 0;
    for (int b = thread_block_[t]; b < thread_block_[t + 1]; ++b) {
      StepAcc& acc = block_acc_[b];
      acc.clear(n_lifters_);
      with_law([&]<class Model, bool Roll>() {
        periodic_ ? pair_forces<Model, Roll, true>(t, b, acc) : pair_forces<Model, Roll, false>(t, b, acc);
      });
      // the walls of particle i touch only particle i
      const int lo = block_begin_[b], hi = block_begin_[b + 1];
      FT* F = force_.data();
      std::uint8_t* C = touched_.data();
      int* W = wall_todo_.data() + lo;
      with_law([&]<class Model, bool Roll>() { wall_forces<Model, Roll>(lo, hi, acc, tb, F, C, W); });
      if (tick) {
        const std::uint64_t k1 = work_clock();
        least(block_force_ticks_[b], k1 - k0);
        k0 = k1;
      }
    }
    const double c1 = profile_ ? thread_cpu_s() : 0;
#pragma omp barrier
    const double c2 = profile_ ? thread_cpu_s() : 0;
    // every block's own sums and cross shares are complete; the update of particle i touches only particle i
    const UpdateArrays arr{pos_m_.data(), vel_.data(), vel_full_step_.data(), pos_at_rebuild_m_.data(),
                           pos_at_near_build_m_.data(), mass_kg_.data(), inv_mass_per_kg_.data(),
                           inv_inertia_per_kg_m2_.data(), last_contact_s_.data(), force_.data(), touched_.data()};
    const double gv[3] = {g.x(), g.y(), g.z()};
    if (tick) k0 = work_clock();
    for (int b = thread_block_update_[t]; b < thread_block_update_[t + 1]; ++b) {
      add_cross_forces(t, b);
      if (near_copy) std::copy(pos_m_.begin() + block_begin_[b], pos_m_.begin() + block_begin_[b + 1], pos_at_near_build_m_.begin() + block_begin_[b]);
      UpdateSums sums;
      update_particles(arr, block_begin_[b], block_begin_[b + 1], dt, gv, now, sums);
      StepAcc& acc = block_acc_[b];
      acc.kinetic_translational_J = sums.kinetic_translational_J, acc.kinetic_rotational_J = sums.kinetic_rotational_J, acc.pe = sums.pe, acc.mx = sums.mx, acc.my = sums.my;
      acc.max_displacement2_m2 = sums.max_displacement2_m2, acc.max_near_displacement2_m2 = sums.max_near_displacement2_m2;
      if (tick) {
        const std::uint64_t k1 = work_clock();
        least(block_update_ticks_[b], k1 - k0);
        k0 = k1;
      }
    }
    if (profile_) {
      prof_.forces_cpu_s[t] += c1 - c0;
      prof_.update_cpu_s[t] += thread_cpu_s() - c2;
    }
  };
  double c_region = 0;
  if (profile_) {
    c_region = thread_cpu_s();
    prof_.serial_step_cpu_s += c_region - c_begin - prof_rebuild_cpu_s_;
  }
  if (T == 1) {
    work(0);
  } else {
#pragma omp parallel num_threads(T)
    work(omp_get_thread_num());
    synchronisations_ += 3;  // the region's start, the barrier between the passes, its end
  }
  if (profile_) c_region = thread_cpu_s();
  // fixed-order reduction over blocks
  StepAcc& s = step_total_;
  s.clear(n_lifters_);
  for (int b = 0; b < blocks_; ++b) {
    const StepAcc& a = block_acc_[b];
    for (int m = 0; m < mechanism_count; ++m)
      for (int k = 0; k < pair_kind_count; ++k) s.diss[m][k] += a.diss[m][k];
    for (int w = 0; w < wall_kind_count; ++w) s.torque[w] += a.torque[w];
    s.wall_power_W += a.wall_power_W;
    s.elastic_energy_J += a.elastic_energy_J;
    s.contacts_ball_ball += a.contacts_ball_ball;
    s.contacts_ball_wall += a.contacts_ball_wall;
    for (int k = 0; k < pair_kind_count; ++k) s.begun[k] += a.begun[k];
    for (int l = 0; l < 3 * n_lifters_; ++l) s.lifter_force_N[l] += a.lifter_force_N[l];
    for (int l = 0; l < n_lifters_; ++l) s.lifter_dissipated_J[l] += a.lifter_dissipated_J[l];
    s.kinetic_translational_J += a.kinetic_translational_J, s.kinetic_rotational_J += a.kinetic_rotational_J, s.pe += a.pe, s.mx += a.mx, s.my += a.my;
    s.max_displacement2_m2 = std::max(s.max_displacement2_m2, a.max_displacement2_m2);
    s.max_near_displacement2_m2 = std::max(s.max_near_displacement2_m2, a.max_near_displacement2_m2);
    if (a.error_kind && a.error_particle < s.error_particle) s.error(a.error_kind, a.error_particle, a.error_value);
    for (const Collision& c : a.ended) finish_collision(c);
  }
  check_step(s);
  ++step_;
  if (!(s.max_displacement2_m2 <= 0.25 * skin_m_ * skin_m_)) rebuild_due_ = true;
  near_rebuild_due_ = !(s.max_near_displacement2_m2 <= 0.25 * near_skin_m_ * near_skin_m_);
  if (profile_) {
    prof_last_step_end_s_ = thread_cpu_s();
    prof_.serial_step_cpu_s += prof_last_step_end_s_ - c_region;
    ++prof_.steps;
  }
}

void Engine::check_step(const StepAcc& s) {
  if (s.error_kind == 1)
    fail("overlap of " + fmt_g(100 * s.error_value) + " % of the smaller radius exceeds overlap_limit_fraction = " +
             fmt_g(100 * settings_.overlap_limit_fraction) + " %",
         s.error_particle,
         "stiffen the materials (larger youngs_modulus_Pa / kn_N_m), lower the impact speeds, or raise "
         "overlap_limit_fraction if such overlaps are acceptable");
  if (s.error_kind == 2)
    fail("a particle touches more than " + std::to_string(wall_slots) + " wall features at once", s.error_particle,
         "check the lifter geometry for narrow gaps smaller than a ball");
  if (!std::isfinite(s.kinetic_translational_J + s.kinetic_rotational_J) || !(s.max_displacement2_m2 == s.max_displacement2_m2)) {
    int bad = -1;
    for (int i = 0; i < n_particles_ && bad < 0; ++i) {
      const Pos& p = pos_m_[i];
      const Vel& v = vel_[i];
      if (!std::isfinite(p.x + p.y + p.z + v.vx + v.vy + v.vz + v.wx + v.wy + v.wz)) bad = i;
    }
    fail("non-finite (NaN or infinite) particle state", bad,
         "reduce timestep_fraction (or timestep_s) or soften the materials; check the inputs for NaN");
  }
}

// ---------------------------------------------------------------- the run
RunRecord Engine::run(const Progress* progress, const StopTest* stop) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_report = t0;
  if (profile_) profile_threads_total(true);
  record_.timestep_s = dt_s_;
  record_.particles = n_particles_;
  record_.threads = threads_;
  const double omega = scene_.mill_speed_rad_s;
  const bool rotating = omega > 0;
  const double period = rotating ? 2 * core::pi / omega : 0;
  const bool settle = !scene_.media.empty() || settings_.settle_given_particles;
  const std::int64_t settle_cap = static_cast<std::int64_t>(std::ceil(settings_.settle_max_s / dt_s_));
  const std::int64_t settle_min = static_cast<std::int64_t>(std::ceil(settings_.settle_min_s / dt_s_));
  // An adaptive run (a stop test and a turning mill) counts both phases in whole revolutions, so that every
  // batch and every test sees the lifters in the same positions: the spin-up at least one revolution (a charge
  // is never measured before it has been turned once) and at most ceil(spinup_revolutions), the window at least
  // one and at most floor(measured_revolutions); both may end earlier at a revolution's end.
  const bool adaptive = stop && *stop && rotating;
  const double spin_revs = adaptive ? std::max(1.0, std::ceil(settings_.spinup_revolutions)) : settings_.spinup_revolutions;
  const double window_revs = adaptive ? std::max(1.0, std::floor(settings_.measured_revolutions)) : settings_.measured_revolutions;
  const double spin_len = rotating ? spin_revs * period : settings_.spinup_s;
  const double window_len = rotating ? window_revs * period : settings_.measured_s;
  const std::int64_t spin_steps = static_cast<std::int64_t>(std::llround(spin_len / dt_s_));
  const std::int64_t window_steps = static_cast<std::int64_t>(std::llround(window_len / dt_s_));
  // batches: one per whole revolution when at least one is measured (a batch of a fraction of a revolution would
  // see the lifters in other positions than its neighbours; a fractional remainder of the window is simulated and
  // counted in the window totals, not in the batch means); otherwise Settings::batches equal parts
  const bool whole_revs = rotating && window_revs >= 1;
  const int nb = whole_revs ? static_cast<int>(std::floor(window_revs)) : (rotating ? 1 : settings_.batches);
  auto revolution_end = [&](std::int64_t r) { return static_cast<std::int64_t>(std::llround(static_cast<double>(r) * period / dt_s_)); };
  auto batch_end_of = [&](int b) -> std::int64_t {  // end (exclusive, steps into the window) of batch b
    if (whole_revs) return std::min(window_steps, revolution_end(b + 1));
    return b + 1 == nb ? window_steps : window_steps * (b + 1) / nb;
  };
  // An adaptive run's finer batches: Settings::batches_per_revolution a revolution (one lifter pitch, where the
  // liner repeats itself), ending with each revolution exactly where its batch ends.
  const int per_rev = adaptive ? settings_.batches_per_revolution : 1;
  auto sub_end_of = [&](std::int64_t q) -> std::int64_t {
    if ((q + 1) % per_rev == 0) return std::min(window_steps, revolution_end((q + 1) / per_rev));
    return std::min(window_steps, static_cast<std::int64_t>(std::llround(static_cast<double>(q + 1) * period / (per_rev * dt_s_))));
  };
  const std::int64_t sample_every =
      rotating ? std::max<std::int64_t>(1, std::llround(period / settings_.samples_per_revolution / dt_s_))
               : (settings_.sample_interval_s > 0 ? std::max<std::int64_t>(1, std::llround(settings_.sample_interval_s / dt_s_)) : 1);

  auto report = [&](const char* phase, double done, double total_phase, double rest_steps) {
    if (!progress || !progress->callback) return;
    const auto now = clock::now();
    if (std::chrono::duration<double>(now - last_report).count() < progress->interval_s) return;
    last_report = now;
    ProgressInfo info;
    info.phase = phase;
    info.phase_done = done;
    info.phase_total = total_phase;
    info.steps = step_;
    info.wall_seconds = std::chrono::duration<double>(now - t0).count();
    info.steps_per_second = static_cast<double>(step_) / std::max(1e-9, info.wall_seconds);
    info.eta_seconds = rest_steps / std::max(1e-9, info.steps_per_second);
    progress->callback(info);
  };

  // --- settle, mill at rest
  omega_rad_s_ = 0;
  spin_start_step_ = 0;
  window_start_step_ = 0;
  if (settle) {
    phase_ = Phase::settle;
    // the settled test (Settings::settle_kinetic_energy_fraction): mean m g r over the particles
    double mgr = 0;
    for (int i = 0; i < n_particles_; ++i) mgr += mass_kg_[i] * pos_m_[i].r;
    mgr *= scene_.gravity_m_s2.norm() / std::max(1, n_particles_);
    const double settled_J = std::max(settings_.settle_kinetic_energy_per_particle_J, settings_.settle_kinetic_energy_fraction * mgr);
    for (std::int64_t k = 0;; ++k) {
      step();
      if (k >= settle_min && k % 100 == 0 && (step_total_.kinetic_translational_J + step_total_.kinetic_rotational_J) / std::max(1, n_particles_) < settled_J)
        break;
      if (k >= settle_cap) {
        std::ostringstream s;
        s << "DEM run failed: the charge did not settle within settle_max_s = " << core::format_general(settings_.settle_max_s, 6)
          << " s (kinetic energy per particle " << fmt_g((step_total_.kinetic_translational_J + step_total_.kinetic_rotational_J) / std::max(1, n_particles_)) << " J, threshold "
          << fmt_g(settled_J) << " J; step " << step_ << ", time step " << fmt_g(dt_s_)
          << " s). Likely fix: lower the restitution, raise settle_max_s or settle_kinetic_energy_fraction";
        throw core::RunError(s.str());
      }
      if ((k & 255) == 0) report("settle", static_cast<double>(k) * dt_s_, settings_.settle_max_s, static_cast<double>(spin_steps + window_steps));
    }
    record_.settle_time_s = dt_s_ * static_cast<double>(step_);
  }
  // --- spin up (discarded)
  phase_ = Phase::spinup;
  omega_rad_s_ = omega;
  spin_start_step_ = step_;
  // Adaptive: the steady-state test at each revolution's end compares the revolution means of the net power and
  // the kinetic energy with the previous revolution's (Settings::spinup_change_tolerance).
  std::int64_t spun = 0;
  std::int64_t spin_revs_done = 0;
  double rev_torque_N_m_s = 0, rev_kinetic_J_s = 0, rev_time_s = 0, last_power_W = NAN, last_kinetic_J = NAN;
  for (std::int64_t k = 0; k < spin_steps; ++k) {
    step();
    ++spun;
    if (adaptive) {
      const StepAcc& s = step_total_;
      double torque = s.torque[0];
      for (int w = 1; w < wall_kind_count; ++w) torque += s.torque[w];
      rev_torque_N_m_s += torque * dt_s_;
      rev_kinetic_J_s += (s.kinetic_translational_J + s.kinetic_rotational_J) * dt_s_;
      rev_time_s += dt_s_;
      if (k + 1 == revolution_end(spin_revs_done + 1)) {
        ++spin_revs_done;
        const double power = omega * rev_torque_N_m_s / rev_time_s, kinetic = rev_kinetic_J_s / rev_time_s;
        const double tol = settings_.spinup_change_tolerance;
        const bool steady = spin_revs_done >= 2 && std::abs(power - last_power_W) <= tol * std::abs(power) &&
                            std::abs(kinetic - last_kinetic_J) <= tol * std::abs(kinetic);
        last_power_W = power, last_kinetic_J = kinetic;
        rev_torque_N_m_s = rev_kinetic_J_s = rev_time_s = 0;
        if (steady) break;
      }
    }
    if ((k & 255) == 0)
      report("spinup", rotating ? static_cast<double>(k) * dt_s_ / period : static_cast<double>(k) * dt_s_,
             rotating ? spin_revs : spin_len, static_cast<double>(spin_steps - k + window_steps));
  }
  record_.spinup_time_s = dt_s_ * static_cast<double>(spun);
  record_.spinup_revolutions = rotating ? record_.spinup_time_s / period : 0;
  // --- measured window
  phase_ = Phase::measure;
  measuring_ = true;
  window_start_step_ = step_;
  const auto tw0 = clock::now();
  DissipationTable diss{};
  double work = 0;
  bool first = true;
  std::int64_t batch_end = batch_end_of(0);
  int batch_k = 0;
  std::int64_t sub_k = 0, sub_end = sub_end_of(0);
  std::array<std::uint64_t, pair_kind_count> begun{};
  // Picture frames: frame j of N follows window step W - S + round((j + 1) S / N), W the window's steps and S one
  // revolution's (or W if the window is shorter), so the N frames split the last revolution evenly, the last at the end.
  // An adaptive window does not know which revolution is its last until it ends: it takes the frames of every
  // revolution the same way and keeps those of the one it stops after.
  const std::int64_t frame_span = rotating ? std::min<std::int64_t>(window_steps, std::llround(period / dt_s_)) : window_steps;
  std::vector<std::int64_t> frame_steps;
  auto frames_over = [&](std::int64_t begin, std::int64_t span) {
    frame_steps.clear();
    for (int j = 0; j < settings_.final_revolution_frames; ++j)
      frame_steps.push_back(std::max<std::int64_t>(1, begin + std::llround(static_cast<double>(span) * (j + 1) /
                                                                              settings_.final_revolution_frames)));
  };
  if (adaptive) frames_over(0, revolution_end(1));
  else frames_over(window_steps - frame_span, frame_span);
  std::size_t next_frame = 0;
  // The estimates of the window so far (at its end, and for the stop test at each revolution's end).
  auto summarise = [&](std::int64_t steps_done) {
    record_.measured_time_s = dt_s_ * static_cast<double>(steps_done);
    record_.measured_steps = steps_done;
    record_.mill_speed_rad_s = omega;
    record_.measured_revolutions = rotating ? record_.measured_time_s / period : 0;
    record_.batches_per_revolution = per_rev;
    auto est = [&](auto get) {
      std::vector<double> v, sub;
      for (const Integrals& b : finished_batches_)
        if (b.time_s > 0) v.push_back(get(b) / b.time_s);
      if (!adaptive) return batch_means(v);
      for (const Integrals& b : finished_sub_batches_)
        if (b.time_s > 0) sub.push_back(get(b) / b.time_s);
      return window_estimate(v, sub);
    };
    record_.torque_N_m = est([](const Integrals& b) { return b.torque_N_m_s; });
    for (int w = 0; w < wall_kind_count; ++w) record_.torque_by_wall_N_m[w] = est([w](const Integrals& b) { return b.torque_by_wall_N_m_s[w]; });
    record_.net_power_W = est([omega](const Integrals& b) { return omega * b.torque_N_m_s; });
    record_.net_power_work_W = est([](const Integrals& b) { return b.wall_work_J; });
    record_.kinetic_energy_J = est([](const Integrals& b) { return b.kinetic_J_s; });
    record_.rotational_energy_J = est([](const Integrals& b) { return b.rotational_J_s; });
    record_.translational_energy_J = est([](const Integrals& b) { return b.kinetic_J_s - b.rotational_J_s; });
    record_.dissipation_W = est([](const Integrals& b) { return b.dissipated_J; });
    record_.contacts_ball_ball = est([](const Integrals& b) { return b.contacts_ball_ball_s; });
    record_.contacts_ball_wall = est([](const Integrals& b) { return b.contacts_ball_wall_s; });
    record_.x_cm_m = est([](const Integrals& b) { return b.x_cm_m_s; });
    record_.y_cm_m = est([](const Integrals& b) { return b.y_cm_m_s; });
    record_.dissipated_J = diss;
    record_.collisions_begun = begun;
    std::uint64_t nbeg = 0;
    for (auto x : begun) nbeg += x;
    record_.collisions_per_s = record_.measured_time_s > 0 ? static_cast<double>(nbeg) / record_.measured_time_s : 0;
  };
  Integrals* const integrals[3] = {&batch_integrals_, &sample_integrals_, &sub_integrals_};
  const int integral_count = adaptive ? 3 : 2;
  std::int64_t window_done = window_steps;
  record_.stop_reason = adaptive ? StopReason::maximum_reached : StopReason::fixed_length;
  for (std::int64_t k = 0; k < window_steps; ++k) {
    step();
    const StepAcc& s = step_total_;
    if (first) {
      mechanical_energy_start_J_ = s.kinetic_translational_J + s.kinetic_rotational_J + s.pe + s.elastic_energy_J;
      first = false;
    }
    double dsum = 0;
    for (int m = 0; m < mechanism_count; ++m)
      for (int q = 0; q < pair_kind_count; ++q) diss[m][q] += s.diss[m][q], dsum += s.diss[m][q];
    for (int q = 0; q < pair_kind_count; ++q) begun[q] += static_cast<std::uint64_t>(s.begun[q]);
    double torque = s.torque[0];
    for (int w = 1; w < wall_kind_count; ++w) torque += s.torque[w];
    work += s.wall_power_W * dt_s_;
    for (int t = 0; t < integral_count; ++t) {
      Integrals* in = integrals[t];
      in->torque_N_m_s += torque * dt_s_;
      for (int w = 0; w < wall_kind_count; ++w) in->torque_by_wall_N_m_s[w] += s.torque[w] * dt_s_;
      in->wall_work_J += s.wall_power_W * dt_s_;
      in->kinetic_J_s += (s.kinetic_translational_J + s.kinetic_rotational_J) * dt_s_;
      in->rotational_J_s += s.kinetic_rotational_J * dt_s_;
      in->dissipated_J += dsum;
      in->contacts_ball_ball_s += s.contacts_ball_ball * dt_s_;
      in->contacts_ball_wall_s += s.contacts_ball_wall * dt_s_;
      in->x_cm_m_s += s.mx / record_.charge_mass_kg * dt_s_;
      in->y_cm_m_s += s.my / record_.charge_mass_kg * dt_s_;
      in->time_s += dt_s_;
    }
    for (int q = 0; q < pair_kind_count; ++q) sample_integrals_.collisions_begun += s.begun[q];
    for (int l = 0; l < n_lifters_; ++l) {
      const double fx = s.lifter_force_N[3 * l], fy = s.lifter_force_N[3 * l + 1], fz = s.lifter_force_N[3 * l + 2];
      const double fm = std::sqrt(fx * fx + fy * fy + fz * fz);
      lifter_force_time_integral_N_s_[l] += fm * dt_s_;
      lifter_force_batch_N_s_[l] += fm * dt_s_;
      lifter_peak_force_N_[l] = std::max(lifter_peak_force_N_[l], fm);
      lifter_dissipated_J_[l] += s.lifter_dissipated_J[l];
    }
    if ((k + 1) % sample_every == 0) take_sample(s);
    for (; next_frame < frame_steps.size() && frame_steps[next_frame] == k + 1; ++next_frame) take_snapshot(record_.frames);
    if (adaptive && k + 1 == sub_end) {
      finished_sub_batches_.push_back(sub_integrals_);
      sub_integrals_ = Integrals{};
      sub_end = sub_end_of(++sub_k);
    }
    bool revolution_done = false;
    if (batch_k < nb && k + 1 == batch_end) {
      finished_batches_.push_back(batch_integrals_);
      batch_integrals_ = Integrals{};
      lifter_force_by_batch_N_s_.push_back(lifter_force_batch_N_s_);
      std::fill(lifter_force_batch_N_s_.begin(), lifter_force_batch_N_s_.end(), 0.0);
      ++batch_k;
      current_batch_ = batch_k;
      revolution_done = true;
      if (batch_k < nb) batch_end = batch_end_of(batch_k);
    }
    if (adaptive && revolution_done) {
      summarise(k + 1);
      if ((*stop)(record_)) {
        record_.stop_reason = StopReason::precision_reached;
        window_done = k + 1;
        break;
      }
      if (batch_k < nb) {  // the next revolution's frames replace this one's
        record_.frames.clear();
        frames_over(k + 1, batch_end - (k + 1));
        next_frame = 0;
      }
    }
    if ((k & 255) == 0)
      report("measure", rotating ? static_cast<double>(k) * dt_s_ / period : static_cast<double>(k) * dt_s_,
             rotating ? window_revs : window_len, static_cast<double>(window_steps - k));
  }
  const auto t1 = clock::now();
  if (profile_) {
    profile_threads_total(false);
    prof_.synchronisations_per_step = step_ > 0 ? static_cast<double>(synchronisations_) / static_cast<double>(step_) : 0;
    record_.thread_profile = prof_;
  }
  // --- summary
  summarise(window_done);
  const double T = record_.measured_time_s;
  record_.steps = step_;
  record_.wall_seconds = std::chrono::duration<double>(t1 - t0).count();
  record_.measured_wall_seconds = std::chrono::duration<double>(t1 - tw0).count();
  record_.particle_steps_per_second = static_cast<double>(n_particles_) * static_cast<double>(step_) / std::max(1e-12, record_.wall_seconds);
  record_.measured_particle_steps_per_second =
      static_cast<double>(n_particles_) * static_cast<double>(record_.measured_steps) / std::max(1e-12, record_.measured_wall_seconds);
  record_.neighbour_rebuilds = rebuilds_;
  record_.wall_work_J = work;
  double dtot = 0;
  for (const auto& row : diss)
    for (double x : row) dtot += x;
  record_.dissipated_total_J = dtot;
  // mechanical energy at the end of the window (state after the last step, evaluated by one more force pass
  // would change the run; the last step's values lag by one step, negligible over a window)
  record_.delta_mechanical_energy_J = (step_total_.kinetic_translational_J + step_total_.kinetic_rotational_J + step_total_.pe + step_total_.elastic_energy_J) - mechanical_energy_start_J_;
  record_.energy_balance_error =
      work != 0 ? (work - dtot - record_.delta_mechanical_energy_J) / std::abs(work) : 0;
  record_.lifter_loads.resize(n_lifters_);
  for (int l = 0; l < n_lifters_; ++l) {
    record_.lifter_loads[l].mean_force_N = T > 0 ? lifter_force_time_integral_N_s_[l] / T : 0;
    record_.lifter_loads[l].peak_force_N = lifter_peak_force_N_[l];
    auto& by_revolution = record_.lifter_loads[l].mean_force_by_revolution_N;
    by_revolution.clear();
    for (std::size_t b = 0; b < lifter_force_by_batch_N_s_.size() && b < finished_batches_.size(); ++b)
      if (finished_batches_[b].time_s > 0) by_revolution.push_back(lifter_force_by_batch_N_s_[b][l] / finished_batches_[b].time_s);
    record_.lifter_loads[l].impact_energy_J = lifter_dissipated_J_[l];
    record_.lifter_loads[l].impact_power_W = T > 0 ? lifter_dissipated_J_[l] / T : 0;
  }
  // memory as allocated (capacities, scratch included): arrays sized by the particles, and those sized by the pairs
  {
    std::size_t per_particle = 0, contacts = 0;
    auto add = [](std::size_t& to, const auto& v) { to += v.capacity() * sizeof(v[0]); };
    auto add_each = [&](std::size_t& to, const auto& vs) {
      for (const auto& v : vs) add(to, v);
    };
    add(per_particle, pos_m_), add(per_particle, vel_), add(per_particle, vel_full_step_), add(per_particle, mass_kg_);
    add(per_particle, inv_mass_per_kg_), add(per_particle, inv_inertia_per_kg_m2_), add(per_particle, last_contact_s_);
    add(per_particle, wall_budget_), add(per_particle, material_), add(per_particle, input_index_), add(per_particle, pos_at_rebuild_m_);
    add(per_particle, pos_at_near_build_m_), add(per_particle, wall_slots_), add(per_particle, wall_slots_used_), add(per_particle, pair_begin_);
    add(per_particle, force_), add(per_particle, touched_), add(per_particle, wall_todo_);
    add(per_particle, scratch_.fill), add(per_particle, scratch_.cstart), add(per_particle, scratch_.cidx);
    add(per_particle, scratch_.cell_of), add(per_particle, scratch_.new_start), add(per_particle, scratch_.inv);
    add(per_particle, scratch_.ob), add(per_particle, scratch_.permute);
    for (const auto& p : scratch_.part) add(per_particle, p.cand), add(per_particle, p.candw);
    add(contacts, pair_j_), add(contacts, pair_i_), add(contacts, pair_state_), add(contacts, pair_touching_);
    add(contacts, active_pairs_), add(contacts, near_pairs_), add_each(contacts, cross_), add_each(contacts, cross_by_target_);
    add(contacts, scratch_.old), add(contacts, scratch_.oj), add(contacts, scratch_.os), add(contacts, pair_wrap_);
    for (const auto& p : scratch_.part) add(contacts, p.j), add(contacts, p.st), add(contacts, p.w);
    record_.bytes_per_particle = n_particles_ > 0 ? per_particle / static_cast<std::size_t>(n_particles_) : 0;
    record_.contact_bytes = contacts;
  }
  record_.final_particles.resize(n_particles_);
  for (int s = 0; s < n_particles_; ++s) {
    Particle& q = record_.final_particles[input_index_[s]];
    q.radius_m = pos_m_[s].r;
    q.material = material_[s];
    q.position_m = Vec3(pos_m_[s].x, pos_m_[s].y, pos_m_[s].z);
    q.velocity_m_s = Vec3(vel_[s].vx, vel_[s].vy, vel_[s].vz);
    q.angular_velocity_rad_s = Vec3(vel_[s].wx, vel_[s].wy, vel_[s].wz);
  }
  record_.final_time_s = dt_s_ * static_cast<double>(step_);
  record_.final_mill_angle_rad = mill_angle();
  if (rotating) record_.final_mill_angle_rad = std::fmod(record_.final_mill_angle_rad, 2 * core::pi);
  return std::move(record_);
}

}  // namespace kernel

namespace {
using kernel::Engine;
using kernel::LinearSpringDashpot;
using kernel::PairConst;
using kernel::pair_constants;

double rayleigh_min(const Scene& scene, const std::vector<Particle>& parts) {
  double t = std::numeric_limits<double>::infinity();
  for (const Particle& p : parts) t = std::min(t, rayleigh_time_s(scene.materials[p.material], p.radius_m));
  return t;
}

double timestep_for(const Scene& scene, const Settings& settings, const std::vector<Particle>& parts) {
  if (settings.timestep_s > 0) return settings.timestep_s;
  if (parts.empty()) return 1e-4;
  if (std::holds_alternative<HertzMindlin>(scene.contact)) return settings.timestep_fraction * rayleigh_min(scene, parts);
  // linear: sqrt(m_min / k_max) over the pair stiffnesses that can occur (particles and walls)
  double m_min = std::numeric_limits<double>::infinity();
  std::vector<bool> used(scene.materials.size(), false);
  for (const Particle& p : parts) {
    const double rho = scene.materials[p.material].density_kg_m3;
    m_min = std::min(m_min, rho * 4.0 / 3.0 * core::pi * p.radius_m * p.radius_m * p.radius_m);
    used[p.material] = true;
  }
  std::vector<bool> used_any = used;
  if (scene.mill) {
    used_any[scene.mill->shell_material] = used_any[scene.mill->lifter_material] = used_any[scene.mill->lid_material] = true;
    for (const int m : scene.mill->row_lifter_materials) used_any[m] = true;
  }
  for (const Plane& pl : scene.planes) used_any[pl.material] = true;
  double k_max = 0;
  for (std::size_t a = 0; a < used.size(); ++a)
    for (std::size_t b = 0; b < used_any.size(); ++b)
      if (used[a] && used_any[b]) {
        const PairConst c = pair_constants<LinearSpringDashpot>(scene.materials[a], scene.materials[b],
                                                                   scene.interaction(static_cast<int>(a), static_cast<int>(b)));
        k_max = std::max({k_max, c.model[0], c.model[1]});  // kn, ks
      }
  return settings.timestep_fraction * std::sqrt(m_min / k_max);
}

std::vector<Particle> all_particles(const Scene& scene, std::uint64_t seed) {
  std::vector<Particle> parts = scene.particles;
  if (!scene.media.empty()) {
    std::vector<Particle> more = fill_media(scene, seed);
    parts.insert(parts.end(), more.begin(), more.end());
  }
  return parts;
}

}  // namespace

double automatic_timestep_s(const Scene& scene, const Settings& settings) {
  return timestep_for(scene, settings, all_particles(scene, 1));
}

RunRecord simulate(const Scene& scene, const Settings& settings, std::uint64_t seed, const Progress* progress, const StopTest* stop) {
  std::vector<std::string> problems = scene.problems();
  for (std::string& s : settings.problems()) problems.push_back("settings: " + s);
  if (!problems.empty()) throw core::InputError(problems);
  std::vector<Particle> parts = all_particles(scene, seed);
  const double dt = timestep_for(scene, settings, parts);
  Engine engine(scene, settings, std::move(parts), dt, seed);
  RunRecord r = engine.run(progress, stop);
  if (std::holds_alternative<HertzMindlin>(scene.contact) && r.particles > 0) r.rayleigh_time_s = rayleigh_min(scene, r.final_particles);
  return r;
}

}  // namespace liftopt::dem

