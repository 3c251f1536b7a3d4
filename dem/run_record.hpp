#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "dem/estimate.hpp"
#include "dem/model.hpp"
#include "dem/scene.hpp"

/// What a run measured (plain data). All averages are over the measured window only.
namespace liftopt::dem {

/// One point of the time series; rates and torques are means over the interval since the previous sample,
/// energies and counts are values at the sample instant.
struct Sample {
  double time_s = 0;                 ///< since the start of the measured window
  double torque_N_m = 0;             ///< torque of the walls on the charge about +z (seed 003 eq 5)
  double power_W = 0;                ///< omega x torque
  double power_work_W = 0;           ///< rate of work of the walls on the particles (seed 000 eqs 1-2)
  double kinetic_energy_J = 0;       ///< translational + rotational (seed 000 eq 3)
  double rotational_energy_J = 0;
  double potential_energy_J = 0;     ///< -m g . x, relative to the origin
  double dissipation_W = 0;          ///< all mechanisms, all pairs
  int contacts_ball_ball = 0;
  int contacts_ball_wall = 0;
  int collisions_begun = 0;          ///< contacts begun in the interval
  double x_cm_m = 0, y_cm_m = 0;     ///< centre of mass of the charge
};

/// One finished contact (a collision): what it dissipated over its life.
struct Collision {
  PairKind kind = PairKind::ball_ball;
  int wall_index = -1;      ///< lifter/lid index for wall contacts, -1 for ball-ball
  int particle = 0;         ///< particle (input order); the lower index for ball-ball
  int other = -1;           ///< other particle for ball-ball
  float begin_s = 0;        ///< since the start of the measured window
  float duration_s = 0;
  float dissipated_J = 0;   ///< all mechanisms over the contact's life
  float max_normal_force_N = 0;
  /// The material pair, the smaller material index first (a wall contact: the particle's and the wall's material).
  std::int16_t material_a = 0, material_b = 0;
};

/// Log-binned histogram of per-collision dissipated energy: bin k holds [lo*10^(k/per_decade), ...).
struct EnergyHistogram {
  double lo_J = 1e-12;
  int bins_per_decade = 5;
  std::array<std::vector<std::uint64_t>, pair_kind_count> counts;  ///< per pair kind; bin 0 also holds < lo
  /// The same collisions split by material pair instead: [a * material_count + b] for materials a <= b (a wall
  /// contact's pair is the particle's material and the wall's), the same bins; over all pairs it sums to counts.
  int material_count = 0;
  std::vector<std::vector<std::uint64_t>> counts_by_material_pair;
  /// Both splits at once, [kind][pair][bin], for the grinding model (objectives/grinding/breakage_rates.hpp), which
  /// must tell a ball-ball nip from a ball hitting an ore particle. The pair index is a * material_count + b as
  /// above for ball_ball (a <= b), but for a wall contact a is the particle's material and b the wall's, unsorted:
  /// a wall of the ore's material would otherwise make "ore particle on a steel liner" and "steel ball on an ore
  /// liner" one entry. Summed over kinds it gives counts_by_material_pair once a wall's (a, b) and (b, a) are
  /// folded together; summed over pairs, counts. Each kind's list of pairs is empty when material_count is 0.
  std::array<std::vector<std::vector<std::uint64_t>>, pair_kind_count> counts_by_kind_and_material_pair;
  /// Sets material_count and sizes the joint split for it (not counts_by_material_pair, which only the window's
  /// histogram has); the lists of bins stay empty until a collision lands in them.
  void size_joint_split(int materials);
  double bin_lower_J(int k) const;
};

/// Particle state at one instant (probe for regime / shoulder / toe / airborne analyses).
struct ParticleState {
  float x_m, y_m, z_m, vx_m_s, vy_m_s, vz_m_s, wx_rad_s, wy_rad_s, wz_rad_s, radius_m;
  float time_since_contact_s;  ///< 0 when in contact now
  std::int16_t material;
  bool in_contact;
};

/// All particles (input order) at one instant.
struct Snapshot {
  double time_s = 0;            ///< since the start of the measured window
  double mill_angle_rad = 0;    ///< omega t, the mill frame's rotation
  std::vector<ParticleState> particles;
};

/// Reservoir-sampled contact force magnitudes of one class, drawn at the sample instants.
struct ForceSamples {
  std::vector<float> normal_N, tangential_N;
  std::uint64_t seen = 0;   ///< contacts offered to the reservoir
  double mean_normal_N() const;
  double mean_tangential_N() const;
  double percentile_normal_N(double p) const;      ///< p in [0, 100]
  double percentile_tangential_N(double p) const;
};

/// Load on one lifter over the window (wear indicator).
struct LifterLoad {
  double mean_force_N = 0;       ///< time mean of |total contact force on the lifter|
  double peak_force_N = 0;       ///< largest |total force| in any step
  std::vector<double> mean_force_by_revolution_N;  ///< mean_force_N of each whole revolution of the window
  double impact_energy_J = 0;    ///< normal-damping + sliding-friction dissipation on this lifter
  double impact_power_W = 0;     ///< impact_energy / window
};

/// Why a run's measured window ended.
enum class StopReason {
  fixed_length,       ///< no stop test: the window Settings::measured_revolutions (or measured_s) asks for
  precision_reached,  ///< the stop test passed at the end of a whole revolution
  maximum_reached,    ///< an adaptive run that measured floor(measured_revolutions) without passing it
};
/// "fixed length", "precision reached", "maximum revolutions reached".
std::string_view stop_reason_name(StopReason r);

/// Where each thread's CPU time went (Settings::profile_threads; all zero otherwise). CPU seconds of each thread
/// (CLOCK_THREAD_CPUTIME_ID), so another process sharing the cores moves them little; a thread's spin-wait at a
/// barrier counts as its CPU time, which is why `wait` is measured as what is left of its total.
struct ThreadProfile {
  std::int64_t steps = 0, rebuilds = 0;
  /// Thread 0 alone, outside the parallel regions: in step() (the near positions' copy, the reduction over blocks,
  /// the checks), in the rebuild (checks, old histories, the particle sort, counts, block assignment), and in
  /// run() between steps (window integrals, samples).
  double serial_step_cpu_s = 0, serial_rebuild_cpu_s = 0, between_steps_cpu_s = 0;
  /// Per thread: the pair and wall forces of its blocks, their cross shares and particle update, its share of
  /// the rebuild's pair search, and its whole CPU time from the first step to the last.
  std::vector<double> forces_cpu_s, update_cpu_s, search_cpu_s, total_cpu_s;
  /// Team synchronisations per step, averaged over the run (a parallel region's start and end count one each,
  /// as does every barrier inside it).
  double synchronisations_per_step = 0;
};

/// Everything a run produced. Estimates are batch means over revolutions (or Settings::batches).
struct RunRecord {
  // --- numerics
  double timestep_s = 0;
  double rayleigh_time_s = 0;        ///< of the smallest particle (Hertz); 0 for linear
  std::int64_t steps = 0;            ///< all phases
  std::int64_t measured_steps = 0;
  int particles = 0;
  int threads = 1;
  double wall_seconds = 0;           ///< whole run
  double measured_wall_seconds = 0;
  double particle_steps_per_second = 0;  ///< particles x steps / wall seconds, whole run
  double measured_particle_steps_per_second = 0;  ///< the same over the measured window alone
  std::int64_t neighbour_rebuilds = 0;
  std::size_t bytes_per_particle = 0;    ///< kernel arrays sized by the particle count (scratch included) / count
  std::size_t contact_bytes = 0;         ///< arrays sized by the neighbour pairs (scratch included), at the end
  ThreadProfile thread_profile;          ///< Settings::profile_threads
  // --- phases
  double settle_time_s = 0;          ///< simulated settling time (0 = no settling)
  double spinup_time_s = 0;
  double measured_time_s = 0;
  double mill_speed_rad_s = 0;
  double charge_mass_kg = 0;
  // --- run length
  StopReason stop_reason = StopReason::fixed_length;
  double spinup_revolutions = 0;     ///< spun up (0 for a mill at rest)
  double measured_revolutions = 0;   ///< measured
  /// Batches per revolution of the estimates (Settings::batches_per_revolution in an adaptive run, 1 otherwise):
  /// the objectives batch their own figures the same way.
  int batches_per_revolution = 1;
  // --- power and torque
  Estimate torque_N_m;                               ///< walls on charge, about +z
  std::array<Estimate, wall_kind_count> torque_by_wall_N_m;  ///< by WallKind: shell, lifter, lid, plane
  Estimate net_power_W;                              ///< omega x torque (seed 003 eq 5)
  Estimate net_power_work_W;                         ///< work of the walls / time (seed 000 eqs 1-2)
  // --- energies
  Estimate kinetic_energy_J;                         ///< translational + rotational, time mean (seed 000 eq 3)
  Estimate translational_energy_J;
  Estimate rotational_energy_J;
  Estimate dissipation_W;                            ///< total dissipation rate
  DissipationTable dissipated_J{};                   ///< window totals by mechanism x pair kind
  /// Energy balance over the window: wall work = dissipated + delta(kinetic + potential + contact elastic).
  double wall_work_J = 0, dissipated_total_J = 0, delta_mechanical_energy_J = 0;
  double energy_balance_error = 0;                   ///< (work - dissipated - delta) / work
  // --- contacts
  Estimate contacts_ball_ball, contacts_ball_wall;   ///< time-mean counts
  std::array<std::uint64_t, pair_kind_count> collisions_begun{};  ///< contacts begun in the window
  double collisions_per_s = 0;                       ///< all kinds
  Estimate x_cm_m, y_cm_m;                           ///< charge centre of mass (gravity torque -M g x_cm)
  // --- time series and probes
  std::vector<Sample> samples;
  std::vector<Collision> collisions;                 ///< capped at Settings::max_collision_records
  bool collisions_truncated = false;
  EnergyHistogram collision_energy;
  /// The same spectra per batch of the window (counts per pair kind and the joint split by kind and material pair,
  /// not counts_by_material_pair; a collision belongs to the batch in which it ends), for the standard errors of what is derived from them (objectives/grinding). An entry beyond the
  /// batches holds the collisions of the window's fractional remainder.
  std::vector<EnergyHistogram> collision_energy_by_batch;
  std::vector<Snapshot> snapshots;
  std::vector<Snapshot> frames;                      ///< Settings::final_revolution_frames, for pictures
  ForceSamples forces_ball_ball, forces_ball_wall;
  std::vector<LifterLoad> lifter_loads;              ///< one per lifter (empty without lifters)
  // --- state at the end (input order; filled media appended after the given particles)
  std::vector<Particle> final_particles;
  double final_time_s = 0;
  double final_mill_angle_rad = 0;
};

}  // namespace liftopt::dem
