#pragma once
// The DEM kernel's private state and the declarations its parts share (dem/simulate.cpp describes the layout).
// Only the kernel's own files include this.
#include <omp.h>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dem/contact/batch.hpp"
#include "dem/contact/law.hpp"
#include "dem/simulate.hpp"
#include "geometry/wall_query.hpp"

namespace liftopt::dem::kernel {

using core::Vec3;

// ---------------------------------------------------------------- storage
struct alignas(32) Pos {
  double x, y, z, r;
};
struct Vel {
  double vx, vy, vz, wx, wy, wz;
};
struct FT {
  double fx, fy, fz, tx, ty, tz;
};

// History of one particle-particle neighbour pair (meaningful while touching).
struct PairState {
  double sx, sy, sz, ut;  // shear displacement of i relative to j; stored tangential elastic_energy_J energy
  double diss, t_begin;   // dissipated over this contact's life; begin time (window clock)
  float fmax, fn, ft;     // peak and latest normal force, latest tangential force squared
  std::uint32_t touching;
};

constexpr int wall_slots = 6;
// The most blocks (Engine: blocks_) a run is split into: at 1 thread each block costs a batch flush and a
// reduction of its sums per step, and 64 keeps that well under a per cent at any particle count.
constexpr int max_blocks = 64;
// A wall slot holds a contact with a wall of WallKind kind (>= 0, the same numbers as geometry::WallKind for
// shell, lifter and lid) or is free.
enum SlotKind : std::int8_t {
  slot_free = -1,
  slot_shell = static_cast<int>(WallKind::shell),
  slot_lifter = static_cast<int>(WallKind::lifter),
  slot_lid = static_cast<int>(WallKind::lid),
  slot_plane = static_cast<int>(WallKind::plane)
};
static_assert(static_cast<int>(geometry::WallKind::shell) == slot_shell &&
              static_cast<int>(geometry::WallKind::lifter) == slot_lifter &&
              static_cast<int>(geometry::WallKind::lid) == slot_lid);

struct WallSlot {
  double sx, sy, sz, ut;
  double diss, t_begin;
  float nx, ny, nz;  // last normal, only to match the contact next step (wall_contact), so float is plenty
  float fmax, fn, ft;
  std::int16_t index, feature;  // wall index and face / corner (geometry::WallContact::feature)
  std::int8_t kind;
  bool seen;
};

// ---------------------------------------------------------------- the particle update (integrate.cpp)
struct UpdateArrays {
  Pos* pos;
  Vel* vel;
  Vel* velp;
  const Pos* pos0;
  const Pos* pos1;  // positions when the near list was built (pos0 where there is none)
  const double *mass, *inv_mass, *inv_inertia;
  double* last_contact_t;
  FT* force;              // cleared for the next step as it is read
  std::uint8_t* touched;  // 1 where the particle had a contact (cleared as well)
};
struct UpdateSums {
  double kinetic_translational_J = 0, kinetic_rotational_J = 0, pe = 0, mx = 0, my = 0, max_displacement2_m2 = 0, max_near_displacement2_m2 = 0;
};

// Central difference for particles [lo, hi) of one block (integrate.cpp).
void update_particles(const UpdateArrays& a, int lo, int hi, double dt, const double g[3], double now, UpdateSums& out);

// Per-thread accumulators for one step.
struct StepAcc {
  DissipationTable diss{};
  double torque[wall_kind_count] = {};  // by WallKind: walls on charge about +z
  double wall_power_W = 0;
  double elastic_energy_J = 0;
  int contacts_ball_ball = 0, contacts_ball_wall = 0;
  std::array<int, pair_kind_count> begun{};
  std::vector<double> lifter_force_N;     // 3 per lifter
  std::vector<double> lifter_dissipated_J;  // normal damping + sliding friction
  std::vector<Collision> ended;
  double kinetic_translational_J = 0, kinetic_rotational_J = 0, pe = 0, mx = 0, my = 0;
  double max_displacement2_m2 = 0, max_near_displacement2_m2 = 0;  // since the last list rebuild, since the near list was built
  // the first error found (smallest particle index)
  int error_kind = 0;  // 0 none, 1 overlap, 2 too many wall contacts
  int error_particle = std::numeric_limits<int>::max();
  double error_value = 0;
  void clear(int lifters) {
    diss = {};
    for (double& x : torque) x = 0;
    wall_power_W = elastic_energy_J = 0;
    contacts_ball_ball = contacts_ball_wall = 0;
    begun = {};
    lifter_force_N.assign(3 * lifters, 0.0);
    lifter_dissipated_J.assign(lifters, 0.0);
    ended.clear();
    kinetic_translational_J = kinetic_rotational_J = pe = mx = my = 0;
    max_displacement2_m2 = max_near_displacement2_m2 = 0;
    error_kind = 0;
    error_particle = std::numeric_limits<int>::max();
  }
  void error(int kind, int particle, double value) {
    if (particle < error_particle) {
      error_kind = kind;
      error_particle = particle;
      error_value = value;
    }
  }
};

/// This thread's CPU time in seconds (CLOCK_THREAD_CPUTIME_ID): for Settings::profile_threads.
double thread_cpu_s();

/// A cheap clock for the per-block work that balances the threads (the time stamp counter on x86; a monotonic
/// clock elsewhere). Its unit does not matter: only ratios between blocks are used.
std::uint64_t work_clock();

/// x with 4 significant digits, for messages.
std::string fmt_g(double x);

// deterministic uniform numbers (splitmix64), the same on every platform
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

// A pair's force and torque on its upper particle j when j lies in a later block than i (Engine: blocks): kept
// and added after the block pass, so that j's sum has the same order whichever thread computed the pair.
struct CrossForce {
  double fx, fy, fz, tx, ty, tz;
  int j;
};

// A contact batch and what its scatter needs: pair index k and particles i, j (pairs), or particle i, its wall
// slot, the contact point and the wall's spin (walls).
struct ThreadBatch {
  ContactBatch law;
  int i[batch_size], j[batch_size], k[batch_size];
  WallSlot* slot[batch_size];
  double cpx[batch_size], cpy[batch_size], w[batch_size];
};

// ---------------------------------------------------------------- the engine
class Engine {
 public:
  Engine(const Scene& scene, const Settings& settings, std::vector<Particle> parts, double dt, std::uint64_t seed);
  RunRecord run(const Progress* progress, const StopTest* stop = nullptr);

 private:
  // phases
  enum class Phase { settle, spinup, measure };
  // Calls f.template operator()<Model, Roll>() with the scene's contact model (contact/) and rolling friction.
  template <class F>
  void with_law(F&& f) {
    if (hertz_) {
      rolling_friction_ ? f.template operator()<HertzMindlinModel, true>() : f.template operator()<HertzMindlinModel, false>();
    } else {
      rolling_friction_ ? f.template operator()<LinearSpringDashpot, true>() : f.template operator()<LinearSpringDashpot, false>();
    }
  }
  void step();
  template <class Model, bool Roll, bool Periodic>
  void pair_forces(int t, int b, StepAcc& acc);
  void add_cross_forces(int t, int b);
  void assign_blocks();
  template <class Model, bool Roll>
  void wall_forces(int lo, int hi, StepAcc& acc, ThreadBatch& tb, FT* F, std::uint8_t* C, int* todo);
  template <class Model, bool Roll>
  void gather_walls(int i, StepAcc& acc, ThreadBatch& tb, int& nb);
  struct WallsDue {
    bool shell, lifter;
  };
  WallsDue walls_due(int i) const;
  template <class Model, bool Roll>
  void wall_contact(int i, int slot_kind, int index, int feature, double gap, double nx, double ny, double nz,
                    const Pos& p, const Vel& v, StepAcc& acc, ThreadBatch& tb, int& nb);
  template <class Model, bool Roll>
  void flush_walls(ThreadBatch& tb, int& nb, StepAcc& acc, FT* F, std::uint8_t* C);
  void end_wall_slot(int i, WallSlot& s, StepAcc& acc);
  void rebuild();
  void sort_particles(const std::vector<int>& order, std::vector<std::pair<std::uint64_t, PairState>>& old);
  void build_pairs(std::vector<std::pair<std::uint64_t, PairState>>& old, bool sort);
  [[noreturn]] void fail(const std::string& cause, int particle, const std::string& fix) const;
  void check_step(const StepAcc& total);
  double mill_angle() const { return omega_rad_s_ * dt_s_ * static_cast<double>(step_ - spin_start_step_); }
  double window_time() const { return dt_s_ * static_cast<double>(step_ - window_start_step_); }
  double abs_time() const { return dt_s_ * static_cast<double>(step_); }  // contact clocks use this
  double window_start_time() const { return dt_s_ * static_cast<double>(window_start_step_); }
  void take_sample(const StepAcc& s);
  void take_snapshot(std::vector<Snapshot>& into);
  void offer_forces();
  void finish_collision(const Collision& c);
  /// The material of the wall a contact of `kind` (not ball_ball) with wall `index` touches.
  int wall_material(PairKind kind, int index) const;

  const Scene& scene_;
  const Settings& settings_;
  double dt_s_;
  Rng rng_;
  int n_particles_ = 0, n_materials_ = 0, threads_ = 1;
  bool hertz_ = true, rolling_friction_ = false, periodic_ = false;
  double period_length_m_ = 0, period_z0_m_ = 0;
  double skin_m_ = 0, radius_min_m_ = 0, radius_max_m_ = 0;
  // particles (slot order; input_index_ maps a slot to the input index)
  std::vector<Pos> pos_m_;
  std::vector<Vel> vel_;
  std::vector<Vel> vel_full_step_;  // predicted full-step velocity v_{n-1/2} + a_{n-1} dt/2, for energy accounting only
  std::vector<double> mass_kg_, inv_mass_per_kg_, inv_inertia_per_kg_m2_, last_contact_s_;
  struct WallBudget {
    double x_m, y_m, z_m, gap_budget_m;  // position at the last wall query and gap - r then (<= 0: query every step)
    double lifter_x_m, lifter_y_m, lifter_z_m, lifter_gap_budget_m;  // the same for the lifters alone, at the
    std::int64_t lifter_query_step;                                   // last full WallQuery, and its step
  };
  std::vector<WallBudget> wall_budget_;
  std::vector<int> material_, input_index_;
  std::vector<int> material_of_input_;  ///< particle material by input index (material_ is in sorted order)
  std::vector<Pos> pos_at_rebuild_m_;  // at the last rebuild (r too, so the update can treat it as a 4-vector)
  std::vector<WallSlot> wall_slots_;        // wall_slots per particle, by input index input_index_ (not moved by the sort)
  std::vector<std::uint8_t> wall_slots_used_;  // wall slots in use per particle (the first wall_slots_used_[i], holes included)
  // Force and torque sums, and 1 where the particle had a contact this step (all zero between steps:
  // update_particles clears what it has read); n_particles_ + threads_ long: slot n_particles_ + t is thread t's sink for the
  // branch-free scatter (written, never read)
  std::vector<FT> force_;
  std::vector<std::uint8_t> touched_;
  std::vector<PairConst> pair_const_;
  // neighbour list (half list, i < j, grouped by i)
  std::vector<int> pair_begin_, pair_j_, pair_i_;  // pair_i_[k]: the i of pair k
  std::vector<PairState> pair_state_;
  std::vector<std::uint8_t> pair_touching_;        // pair_state_[k].touching, compact for the branch-free first pass
  // periodic slice: the image of pair k, z_j + pair_wrap_[k] L is the copy of j nearest i (the positions are
  // wrapped only at a rebuild, so it stays the same until the next one); empty otherwise
  std::vector<std::int8_t> pair_wrap_;
  // Results do not depend on the thread count: the particles are split into blocks (contiguous slot ranges, at
  // every rebuild, balanced by pair count; their number follows from the particle count alone), and a thread
  // takes whole blocks. Every sum a block makes (its StepAcc, its particles' forces from the pairs of its own
  // i, its update's energies) runs in slot and pair order; a pair whose j lies in a later block leaves j's
  // share in the block's cross_ list, which j's block adds after the barrier in block order. The blocks' sums
  // are then added in block order.
  int blocks_ = 1;
  std::vector<int> block_begin_;        // blocks_ + 1 slot boundaries
  std::vector<int> block_first_source_; // per block: the first block with a pair reaching into it
  std::vector<std::uint64_t> block_reach_;  // per block: bit r set where one of its pairs reaches into block r
  // Whole blocks per thread, contiguous: threads_ + 1 block boundaries for the force pass (pairs and walls) and
  // for the update pass (cross shares and the particle update), each balanced (balance_blocks) by its pass's
  // measured work per block over the steps since the last rebuild; which thread computes a block changes no sum.
  std::vector<int> thread_block_, thread_block_update_;
  // per block, the least work_clock() ticks its force and update passes took in one step since the last rebuild
  // (the least, so that a step in which the thread was preempted or another process stole its cache does not
  // count; the work itself changes little over a list's life)
  std::vector<std::uint64_t> block_force_ticks_, block_update_ticks_;
  std::vector<std::vector<CrossForce>> cross_;  // per block, the first cross_count_[b] in use this step
  std::vector<int> cross_count_;
  // per block, its cross shares stably sorted by the block of j: those for block r at
  // cross_begin_[b][r] .. cross_begin_[b][r + 1] - 1, so that block r reads its own alone
  std::vector<std::vector<CrossForce>> cross_by_target_;
  std::vector<std::array<int, max_blocks + 1>> cross_begin_;
  std::vector<std::uint8_t> block_of_;  // per slot: its block
  std::vector<int> active_pairs_;       // the active pairs, block b's at pair_begin_[block_begin_[b]]
  std::vector<int> wall_todo_;  // the particles whose walls need work this step (at the block's slots)
  // the near list (build_near), block b's at pair_begin_[block_begin_[b]], the positions it was built at, and
  // whether it is built this step
  std::vector<int> near_pairs_;
  std::vector<int> near_count_;  // per block
  std::vector<Pos> pos_at_near_build_m_;
  double near_skin_m_ = 0;
  bool near_rebuild_due_ = true;
  std::vector<std::unique_ptr<ThreadBatch>> thread_batch_;  // per thread
  int rebuilds_ = 0;
  // Settings::profile_threads: per-thread CPU seconds (ThreadProfile), team synchronisations
  bool profile_ = false;
  ThreadProfile prof_;
  double prof_last_step_end_s_ = -1, prof_rebuild_cpu_s_ = 0, prof_region_cpu_s_ = 0;
  std::int64_t synchronisations_ = 0;
  void profile_threads_total(bool start);  // each thread's CPU clock, at the run's start (subtracted) and end
  struct Scratch {  // rebuild buffers, kept so a rebuild allocates nothing once warm
    std::vector<std::pair<std::uint64_t, PairState>> old;
    std::vector<int> ob, oj, fill, cstart, cidx, cell_of, new_start, inv;
    std::vector<const PairState*> os;
    std::vector<std::int64_t> search_work;  // the pair search's work, running sums per thread's count share (build_pairs)
    std::vector<unsigned char> permute;  // sort_particles' buffer
    struct Part {  // one thread's share of the pair search (build_pairs)
      std::vector<int> j, cand;
      std::vector<PairState> st;
      std::vector<std::int8_t> w, candw;
    };
    std::vector<Part> part;  // per thread
  } scratch_;
  // walls
  std::unique_ptr<geometry::WallQuery> wall_query_;
  double shell_radius_m_ = 0, mill_length_m_ = 0;
  int n_lifters_ = 0;
  int mill_material_[3] = {0, 0, 0};
  std::vector<int> lifter_material_;  // by global lifter number: its row's material
  double omega_rad_s_ = 0;  // current mill speed (0 while settling)
  double cos_mill_angle_ = 1, sin_mill_angle_ = 0, cos_step_angle_minus_1_ = 0, sin_step_angle_ = 0;  // mill angle; cos(w dt) - 1, sin(w dt)
  // clock
  std::int64_t step_ = 0, spin_start_step_ = 0, window_start_step_ = 0;
  Phase phase_ = Phase::settle;
  bool measuring_ = false;
  std::vector<StepAcc> block_acc_;  // per block
  StepAcc step_total_;
  bool rebuild_due_ = true;
  // results
  RunRecord record_;
  // window integrals
  struct Integrals {  // time integrals over a batch or a sample interval
    double torque_N_m_s = 0, torque_by_wall_N_m_s[wall_kind_count] = {}, wall_work_J = 0, kinetic_J_s = 0,
           rotational_J_s = 0, dissipated_J = 0, contacts_ball_ball_s = 0, contacts_ball_wall_s = 0, x_cm_m_s = 0,
           y_cm_m_s = 0, collisions_begun = 0;
    double time_s = 0;
  } batch_integrals_, sample_integrals_, sub_integrals_;
  std::vector<Integrals> finished_batches_;
  std::vector<Integrals> finished_sub_batches_;  // an adaptive run's batches of Settings::batches_per_revolution a revolution
  int current_batch_ = 0;  // the batch (whole revolution) of the window being measured: finished batches so far
  std::vector<double> lifter_force_time_integral_N_s_, lifter_peak_force_N_, lifter_dissipated_J_;
  // the same force integral over the batch (whole revolution) being measured, and over each finished one
  std::vector<double> lifter_force_batch_N_s_;
  std::vector<std::vector<double>> lifter_force_by_batch_N_s_;
  int samples_taken_ = 0;
  double mechanical_energy_start_J_ = 0;  // KE + PE + contact elastic_energy_J at the window start
};


}  // namespace liftopt::dem::kernel
