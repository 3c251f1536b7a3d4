// The DEM kernel: leapfrog (central-difference, seed 001 eqs 4-5) integration of polydisperse spheres with a
// Verlet neighbour list over a cell grid, linear or Hertz-Mindlin contacts, and walls from the geometry layer's
// rotating-frame query. Layout: small AoS bundles (position+radius, velocity+spin) that the pair loop gathers by
// index, flat per-pair history next to the neighbour list, per-thread force buffers summed in a fixed order.
#include "dem/simulate.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/wall_query.hpp"

namespace liftopt::dem {
namespace {

using core::Vec3;

// ---------------------------------------------------------------- per-pair constants of a material pair
struct PairConst {
  double mu = 0, mur = 0;
  double kn_lin = 0, ks_lin = 0, damp_lin = 0;  // linear: series stiffnesses; c = damp_lin sqrt(m* kn)
  double e_star = 0, g_star = 0;                 // Hertz-Mindlin
  double gn_fac = 0;                             // gamma_n = gn_fac sqrt(sqrt(R* d) m*)
  double gt_ratio = 0;                           // gamma_t / gamma_n = sqrt(St / Sn)
};

// -ln e / sqrt(ln^2 e + pi^2): the damping ratio that gives restitution e for a linear oscillator (seed 003 eq 3).
double damping_ratio(double e) {
  if (e >= 1) return 0;
  const double l = std::log(e);
  return -l / std::sqrt(l * l + core::pi * core::pi);
}

PairConst make_pair(const Material& a, const Material& b) {
  PairConst c;
  c.mu = std::min(a.friction, b.friction);
  c.mur = std::min(a.rolling_friction, b.rolling_friction);
  const double e = std::min(a.restitution, b.restitution);
  c.kn_lin = a.kn_N_m * b.kn_N_m / (a.kn_N_m + b.kn_N_m);
  c.ks_lin = a.ks_N_m * b.ks_N_m / (a.ks_N_m + b.ks_N_m);
  c.damp_lin = 2 * damping_ratio(e);
  // seed 003 eqs 1-4 in the LIGGGHTS form: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2, 1/G* = 2(2-nu1)(1+nu1)/E1 + ...
  const double ea = a.youngs_modulus_Pa, eb = b.youngs_modulus_Pa, na = a.poisson_ratio, nb = b.poisson_ratio;
  c.e_star = 1 / ((1 - na * na) / ea + (1 - nb * nb) / eb);
  c.g_star = 1 / (2 * (2 - na) * (1 + na) / ea + 2 * (2 - nb) * (1 + nb) / eb);
  // beta = ln e / sqrt(ln^2 e + pi^2) = -damping_ratio; gamma_n = -2 sqrt(5/6) beta sqrt(Sn m*), Sn = 2 E* sqrt(R* d)
  c.gn_fac = 2 * std::sqrt(5.0 / 6.0) * damping_ratio(e) * std::sqrt(2 * c.e_star);
  c.gt_ratio = std::sqrt(8 * c.g_star / (2 * c.e_star));
  return c;
}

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
  double sx, sy, sz, ut;  // shear displacement of i relative to j; stored tangential elastic energy
  double diss, t_begin;   // dissipated over this contact's life; begin time (window clock)
  float fmax, fn, ft;     // peak and latest normal force, latest tangential force squared
  std::uint32_t touching;
};

constexpr int wall_slots = 6;
enum SlotKind : std::int8_t { slot_free = -1, slot_shell = 0, slot_lifter = 1, slot_lid = 2, slot_plane = 3 };

struct WallSlot {
  double sx, sy, sz, ut;
  double nx, ny, nz;
  double diss, t_begin;
  float fmax, fn, ft;
  std::int16_t index;
  std::int8_t kind;
  bool seen;
};

// Contact law input/output (all in the lab frame; "i" is the particle, "other" the neighbour or the wall).
struct LawIn {
  double nx, ny, nz;     // unit normal, from the other body towards i
  double delta, reff, meff;
  double vrx, vry, vrz;  // velocity of i's material point at the contact relative to the other's
  double wrx, wry, wrz;  // angular velocity of i relative to the other
  // the same two at the full step (v_{n-1/2} + a_{n-1} dt/2): the forces use the half-step velocities (as
  // LIGGGHTS), but the power a force absorbs over the step is force x full-step velocity, which is what makes the
  // dissipation add up to the kinetic energy lost (a half-step velocity overstates it by O(dt / t_contact))
  double vfx, vfy, vfz, wfx, wfy, wfz;
};
struct LawOut {
  double fx, fy, fz;  // force on i
  double mx, my, mz;  // rolling torque on i
  double fn_el, fn, ft2;  // ft2 = |Ft|^2 (the root is taken only where a probe needs it)
  double d_nd, d_td, d_sf, d_rf;  // dissipated this step by mechanism
  double u_n;                     // normal elastic energy
};

// Seed 003 eqs 1-4 (Hertz-Mindlin) or the linear PFC law, tangential history with Coulomb cap, CDT rolling.
template <bool Hertz, bool Roll>
[[gnu::always_inline]] inline void contact_law(const PairConst& pc, const LawIn& in, double& sx, double& sy, double& sz, double& ut,
                        double dt, LawOut& o) {
  double kn, kt, gn, gt;
  if constexpr (Hertz) {
    const double sq = std::sqrt(in.reff * in.delta);
    kn = (4.0 / 3.0) * pc.e_star * sq;  // F = 4/3 E* sqrt(R*) d^1.5
    kt = 8 * pc.g_star * sq;            // St
    gn = pc.gn_fac * std::sqrt(sq * in.meff);
    gt = gn * pc.gt_ratio;
    o.u_n = 0.4 * kn * in.delta * in.delta;  // 8/15 E* sqrt(R*) d^2.5
  } else {
    kn = pc.kn_lin;
    kt = pc.ks_lin;
    gn = pc.damp_lin * std::sqrt(kn * in.meff);
    gt = 0;
    o.u_n = 0.5 * kn * in.delta * in.delta;
  }
  const double vn = in.vrx * in.nx + in.vry * in.ny + in.vrz * in.nz;  // > 0 separating
  o.fn_el = kn * in.delta;
  o.fn = o.fn_el - gn * vn;
  const double vnf = in.vfx * in.nx + in.vfy * in.ny + in.vfz * in.nz;
  o.d_nd = gn * vn * vnf * dt;
  const double vtx = in.vrx - vn * in.nx, vty = in.vry - vn * in.ny, vtz = in.vrz - vn * in.nz;
  // keep the shear spring in the current tangent plane, preserving its length (LIGGGHTS tangential_history)
  const double sn = sx * in.nx + sy * in.ny + sz * in.nz;
  const double s2_old = sx * sx + sy * sy + sz * sz;
  if (s2_old > 0) {
    sx -= sn * in.nx;
    sy -= sn * in.ny;
    sz -= sn * in.nz;
    // length kept: factor sqrt(1 / (1 - x)), x = sn^2 / |s|^2 (the normal turns by a tiny angle per step, so
    // x ~ 1e-6 and the series 1 + x/2 + 3x^2/8 is exact to round-off; the root only for large turns)
    const double x = sn * sn / s2_old;
    const double f = x < 1e-3 ? 1 + x * (0.5 + 0.375 * x) : (x < 1 ? std::sqrt(1 / (1 - x)) : 0.0);
    sx *= f;
    sy *= f;
    sz *= f;
  }
  sx += vtx * dt;
  sy += vty * dt;
  sz += vtz * dt;
  double ftx = -kt * sx - gt * vtx, fty = -kt * sy - gt * vty, ftz = -kt * sz - gt * vtz;
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const double cap = pc.mu * std::abs(o.fn);
  const bool slip = ft2 > cap * cap;
  if (slip) {
    const double f = cap / std::sqrt(ft2);
    ftx *= f;
    fty *= f;
    ftz *= f;
    if (kt > 0) {
      const double ik = 1 / kt;
      sx = -(ftx + gt * vtx) * ik;
      sy = -(fty + gt * vty) * ik;
      sz = -(ftz + gt * vtz) * ik;
    }
  }
  // tangential dissipation = work done on the contact by the relative motion - change of stored energy
  const double ut_new = 0.5 * kt * (sx * sx + sy * sy + sz * sz);
  const double vfx = in.vfx - vnf * in.nx, vfy = in.vfy - vnf * in.ny, vfz = in.vfz - vnf * in.nz;
  const double d_t = -(ftx * vfx + fty * vfy + ftz * vfz) * dt - (ut_new - ut);
  ut = ut_new;
  o.d_td = slip ? 0 : d_t;
  o.d_sf = slip ? d_t : 0;
  o.fx = o.fn * in.nx + ftx;
  o.fy = o.fn * in.ny + fty;
  o.fz = o.fn * in.nz + ftz;
  o.ft2 = slip ? cap * cap : ft2;
  o.mx = o.my = o.mz = 0;
  o.d_rf = 0;
  if constexpr (Roll) {
    if (pc.mur > 0) {
      // constant directional torque (LIGGGHTS rolling_friction cdt): M = -mu_r R* |Fn| w_rel / |w_rel|, w_rel
      // projected on the tangent plane (spin about the normal is not rolling)
      const double wn = in.wrx * in.nx + in.wry * in.ny + in.wrz * in.nz;
      const double wx = in.wrx - wn * in.nx, wy = in.wry - wn * in.ny, wz = in.wrz - wn * in.nz;
      const double w2 = wx * wx + wy * wy + wz * wz;
      if (w2 > 1e-300) {
        const double wm = std::sqrt(w2);
        const double m = pc.mur * in.reff * std::abs(o.fn_el);
        const double f = m / wm;
        o.mx = -f * wx;
        o.my = -f * wy;
        o.mz = -f * wz;
        o.d_rf = f * (wx * in.wfx + wy * in.wfy + wz * in.wfz) * dt;
      }
    }
  }
}

// Per-thread accumulators for one step.
struct StepAcc {
  DissipationTable diss{};
  double torque[4] = {0, 0, 0, 0};  // shell, lifter, lid, plane: walls on charge about +z
  double power_work = 0;
  double elastic = 0;
  int contacts_bb = 0, contacts_bw = 0;
  std::array<int, pair_kind_count> begun{};
  std::vector<double> lifter_f;     // 3 per lifter
  std::vector<double> lifter_diss;  // normal damping + sliding friction
  std::vector<Collision> ended;
  double ke_t = 0, ke_r = 0, pe = 0, mx = 0, my = 0;
  double max_disp2 = 0;
  // the first error found (smallest particle index)
  int err_kind = 0;  // 0 none, 1 overlap, 2 too many wall contacts
  int err_particle = std::numeric_limits<int>::max();
  double err_value = 0;
  void clear(int lifters) {
    diss = {};
    for (double& x : torque) x = 0;
    power_work = elastic = 0;
    contacts_bb = contacts_bw = 0;
    begun = {};
    lifter_f.assign(3 * lifters, 0.0);
    lifter_diss.assign(lifters, 0.0);
    ended.clear();
    ke_t = ke_r = pe = mx = my = 0;
    max_disp2 = 0;
    err_kind = 0;
    err_particle = std::numeric_limits<int>::max();
  }
  void error(int kind, int particle, double value) {
    if (particle < err_particle) {
      err_kind = kind;
      err_particle = particle;
      err_value = value;
    }
  }
};

std::string fmt_g(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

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

// ---------------------------------------------------------------- the engine
class Engine {
 public:
  Engine(const Scene& scene, const Settings& settings, std::vector<Particle> parts, double dt, std::uint64_t seed);
  RunRecord run(const Progress* progress);

 private:
  // phases
  enum class Phase { settle, spinup, measure };
  void step();
  template <bool Hertz, bool Roll, bool Periodic>
  void pair_forces(int t, StepAcc& acc);
  template <bool Hertz, bool Roll>
  void wall_forces(int i, StepAcc& acc);
  template <bool Hertz, bool Roll>
  void wall_contact(int i, int slot_kind, int index, double gap, double nx, double ny, double nz, const Pos& p,
                    const Vel& v, StepAcc& acc, FT& f);
  void end_wall_slot(int i, WallSlot& s, StepAcc& acc);
  void rebuild();
  void reorder();
  void build_pairs(const std::vector<std::pair<std::uint64_t, PairState>>& old);
  [[noreturn]] void fail(const std::string& cause, int particle, const std::string& fix) const;
  void check_step(const StepAcc& total);
  double mill_angle() const { return omega_ * dt_ * static_cast<double>(step_ - spin_start_step_); }
  double window_time() const { return dt_ * static_cast<double>(step_ - window_start_step_); }
  double abs_time() const { return dt_ * static_cast<double>(step_); }  // contact clocks use this
  double window_start_time() const { return dt_ * static_cast<double>(window_start_step_); }
  void take_sample(const StepAcc& s);
  void take_snapshot(std::vector<Snapshot>& into);
  void offer_forces();
  void finish_collision(const Collision& c);

  const Scene& scene_;
  const Settings& settings_;
  double dt_;
  Rng rng_;
  int n_ = 0, nm_ = 0, threads_ = 1;
  bool hertz_ = true, roll_ = false, periodic_ = false;
  double period_len_ = 0, period_z0_ = 0;
  double skin_ = 0, r_min_ = 0, r_max_ = 0;
  // particles (slot order; id_ maps a slot to the input index)
  std::vector<Pos> pos_;
  std::vector<Vel> vel_;
  std::vector<Vel> velp_;  // predicted full-step velocity v_{n-1/2} + a_{n-1} dt/2, for energy accounting only
  std::vector<double> mass_, inv_mass_, inv_inertia_, last_contact_t_;
  struct WallBudget {
    double x, y, z, b0;  // position at the last wall query and gap - r then (<= 0: query every step)
    std::int64_t step;
    double lx, ly, lz, lb0;  // the same for the lifters alone, at the last full WallQuery
    std::int64_t lstep;
  };
  std::vector<WallBudget> budget_;
  std::vector<int> mat_, id_;
  std::vector<Vec3> pos0_;  // at the last rebuild
  std::vector<WallSlot> slots_;
  std::vector<std::uint8_t> active_;  // wall slots in use per particle
  std::vector<std::vector<FT>> fbuf_;  // per thread
  std::vector<std::vector<int>> cbuf_;  // per thread contact counts
  std::vector<FT> fwall_;
  std::vector<int> cwall_;
  std::vector<PairConst> pc_;
  // neighbour list (half list, i < j, grouped by i)
  std::vector<int> pstart_, pj_;
  std::vector<PairState> pst_;
  std::vector<std::uint8_t> ptouch_;        // pst_[k].touching, compact for the branch-free first pass
  std::vector<std::vector<int>> act_;       // per thread: the active pairs of one particle
  std::vector<int> thread_begin_;  // i ranges per thread, balanced by pair count
  int rebuilds_ = 0;
  struct Scratch {  // rebuild buffers, kept so a rebuild allocates nothing once warm
    std::vector<std::pair<std::uint64_t, PairState>> old;
    std::vector<int> ob, oj, fill, cstart, cidx, cell_of, new_start, new_j;
    std::vector<const PairState*> os;
    std::vector<PairState> new_st;
  } scr_;
  // walls
  std::unique_ptr<geometry::WallQuery> wq_;
  double shell_r_ = 0, mill_len_ = 0;
  int lifters_ = 0;
  int mill_mat_[3] = {0, 0, 0};
  double omega_ = 0;  // current mill speed (0 while settling)
  double cos_t_ = 1, sin_t_ = 0, cos_d_ = 0, sin_d_ = 0;  // mill angle; cos(w dt) - 1, sin(w dt)
  // clock
  std::int64_t step_ = 0, spin_start_step_ = 0, window_start_step_ = 0;
  Phase phase_ = Phase::settle;
  bool measuring_ = false;
  std::vector<StepAcc> acc_;
  StepAcc total_;
  bool need_rebuild_ = true;
  // results
  RunRecord rec_;
  // window integrals
  struct Integrals {
    double torque = 0, torque_w[4] = {0, 0, 0, 0}, power_work = 0, ke = 0, ke_r = 0, diss = 0, cbb = 0, cbw = 0,
           xcm = 0, ycm = 0, begun = 0;
    double time = 0;
  } batch_, sample_;
  std::vector<Integrals> batches_;
  std::vector<double> lifter_mean_f_, lifter_peak_f_, lifter_diss_;
  int samples_taken_ = 0;
  std::uint64_t collisions_seen_ = 0;
  double mech_start_ = 0;  // KE + PE + contact elastic at the window start
};

Engine::Engine(const Scene& scene, const Settings& settings, std::vector<Particle> parts, double dt, std::uint64_t seed)
    : scene_(scene), settings_(settings), dt_(dt), rng_{seed ^ 0x5DEECE66Dull} {
  n_ = static_cast<int>(parts.size());
  nm_ = static_cast<int>(scene.materials.size());
  threads_ = std::max(1, settings.threads);
  // Each thread owns a fixed range of pairs: OpenMP must not hand out fewer threads than asked for, or the
  // ranges of the missing ones would be skipped.
  omp_set_dynamic(0);
  if (threads_ > 1 && omp_get_thread_limit() < threads_) threads_ = omp_get_thread_limit();
  hertz_ = std::holds_alternative<HertzMindlin>(scene.contact);
  pc_.resize(static_cast<std::size_t>(nm_ * nm_));
  bool any_mur = false;
  for (int a = 0; a < nm_; ++a)
    for (int b = 0; b < nm_; ++b) {
      pc_[a * nm_ + b] = make_pair(scene.materials[a], scene.materials[b]);
      any_mur = any_mur || pc_[a * nm_ + b].mur > 0;
    }
  roll_ = scene.rolling_friction && any_mur;
  if (scene.mill) {
    wq_ = std::make_unique<geometry::WallQuery>(scene.mill->geometry);
    shell_r_ = scene.mill->geometry.radius_m();
    mill_len_ = scene.mill->geometry.length_m;
    lifters_ = scene.mill->geometry.lifters.count;
    mill_mat_[0] = scene.mill->shell_material;
    mill_mat_[1] = scene.mill->lifter_material;
    mill_mat_[2] = scene.mill->lid_material;
    if (scene.mill->geometry.periodic_axial) {
      periodic_ = true;
      period_len_ = mill_len_;
      period_z0_ = 0;
    }
  } else if (scene.periodic_length_m) {
    periodic_ = true;
    period_len_ = *scene.periodic_length_m;
    period_z0_ = 0;
  }
  pos_.resize(n_);
  vel_.resize(n_);
  mass_.resize(n_);
  inv_mass_.resize(n_);
  inv_inertia_.resize(n_);
  budget_.assign(n_, WallBudget{0, 0, 0, -1.0, 0, 0, 0, 0, -1.0, 0});
  last_contact_t_.assign(n_, -std::numeric_limits<double>::infinity());
  mat_.resize(n_);
  id_.resize(n_);
  pos0_.resize(n_);
  WallSlot free_slot{};
  free_slot.kind = slot_free;
  slots_.assign(static_cast<std::size_t>(n_) * wall_slots, free_slot);
  active_.assign(n_, 0);
  r_min_ = std::numeric_limits<double>::infinity();
  r_max_ = 0;
  double mass_total = 0;
  for (int i = 0; i < n_; ++i) {
    const Particle& p = parts[i];
    const double rho = scene.materials[p.material].density_kg_m3;
    const double m = rho * 4.0 / 3.0 * core::pi * p.radius_m * p.radius_m * p.radius_m;
    pos_[i] = {p.position_m.x(), p.position_m.y(), p.position_m.z(), p.radius_m};
    vel_[i] = {p.velocity_m_s.x(), p.velocity_m_s.y(), p.velocity_m_s.z(), p.angular_velocity_rad_s.x(),
               p.angular_velocity_rad_s.y(), p.angular_velocity_rad_s.z()};
    mass_[i] = m;
    inv_mass_[i] = 1 / m;
    inv_inertia_[i] = 1 / (0.4 * m * p.radius_m * p.radius_m);
    mat_[i] = p.material;
    id_[i] = i;
    r_min_ = std::min(r_min_, p.radius_m);
    r_max_ = std::max(r_max_, p.radius_m);
    mass_total += m;
  }
  if (n_ == 0) r_min_ = r_max_ = 0;
  rec_.charge_mass_kg = mass_total;
  skin_ = settings.skin_fraction * r_min_;
  if (periodic_ && period_len_ < 2 * (2 * r_max_ + skin_))
    throw core::InputError("periodic axial length " + fmt_g(period_len_) + " m is shorter than twice the interaction range " +
                           fmt_g(2 * (2 * r_max_ + skin_)) + " m (2 x (largest diameter + skin)); use a longer slice");
  velp_ = vel_;
  fbuf_.assign(threads_, std::vector<FT>(n_));
  cbuf_.assign(threads_, std::vector<int>(n_));
  fwall_.resize(n_);
  cwall_.resize(n_);
  acc_.resize(threads_);
  act_.resize(threads_);
  lifter_mean_f_.assign(lifters_, 0.0);
  lifter_peak_f_.assign(lifters_, 0.0);
  lifter_diss_.assign(lifters_, 0.0);
}

void Engine::fail(const std::string& cause, int particle, const std::string& fix) const {
  std::ostringstream s;
  s << "DEM run failed: " << cause << " at t = " << fmt_g(dt_ * static_cast<double>(step_)) << " s (step " << step_;
  if (particle >= 0) {
    const Pos& p = pos_[particle];
    s << ", particle " << id_[particle] << " of radius " << fmt_g(p.r) << " m at (" << fmt_g(p.x) << ", " << fmt_g(p.y)
      << ", " << fmt_g(p.z) << ") m";
  }
  s << ", time step " << fmt_g(dt_) << " s). Likely fix: " << fix;
  throw core::RunError(s.str());
}

// ---------------------------------------------------------------- neighbour list
void Engine::rebuild() {
  // particles leaving the mill (never a silently wrong number)
  for (int i = 0; i < n_; ++i) {
    const Pos& p = pos_[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
      fail("non-finite position", i, "reduce timestep_fraction (or the time step) or soften the materials");
    if (scene_.mill) {
      if (p.x * p.x + p.y * p.y > shell_r_ * shell_r_)
        fail("a particle left the mill through the shell (centre " + fmt_g(std::sqrt(p.x * p.x + p.y * p.y)) +
                 " m from the axis, shell radius " + fmt_g(shell_r_) + " m)",
             i, "reduce the time step or stiffen the shell material (kn_N_m / youngs_modulus_Pa); check the fill");
      if (!periodic_ && (p.z < 0 || p.z > mill_len_))
        fail("a particle left the mill past a lid (z = " + fmt_g(p.z) + " m, lids at 0 and " + fmt_g(mill_len_) + " m)",
             i, "reduce the time step or stiffen the lid material");
    }
  }
  if (n_ == 0) {
    pstart_.assign(1, 0);
    thread_begin_.assign(threads_ + 1, 0);
    need_rebuild_ = false;
    return;
  }
  if (periodic_)
    for (Pos& p : pos_) p.z -= period_len_ * std::floor((p.z - period_z0_) / period_len_);
  if (settings_.reorder_every_rebuilds > 0 && rebuilds_ % settings_.reorder_every_rebuilds == 0) reorder();
  // keep the touching pairs' history, keyed by (i, j) slot indices
  std::vector<std::pair<std::uint64_t, PairState>>& old = scr_.old;
  old.clear();
  for (int i = 0; i + 1 < static_cast<int>(pstart_.size()); ++i)
    for (int k = pstart_[i]; k < pstart_[i + 1]; ++k)
      if (pst_[k].touching) old.emplace_back((static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(pj_[k]), pst_[k]);
  build_pairs(old);
  for (int i = 0; i < n_; ++i) pos0_[i] = Vec3(pos_[i].x, pos_[i].y, pos_[i].z);
  ++rebuilds_;
  need_rebuild_ = false;
}

namespace cells {
struct Grid {
  double x0, y0, z0, inv;
  int nx, ny, nz;
  int cell(double x, double y, double z) const {
    const int cx = std::clamp(static_cast<int>((x - x0) * inv), 0, nx - 1);
    const int cy = std::clamp(static_cast<int>((y - y0) * inv), 0, ny - 1);
    const int cz = std::clamp(static_cast<int>((z - z0) * inv), 0, nz - 1);
    return (cz * ny + cy) * nx + cx;
  }
};
}  // namespace cells

static cells::Grid make_grid(const std::vector<Pos>& pos, double cell, bool periodic, double z0, double lz) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const Pos& p : pos) {
    lo[0] = std::min(lo[0], p.x), hi[0] = std::max(hi[0], p.x);
    lo[1] = std::min(lo[1], p.y), hi[1] = std::max(hi[1], p.y);
    lo[2] = std::min(lo[2], p.z), hi[2] = std::max(hi[2], p.z);
  }
  cells::Grid g{};
  // grow cells if the box is huge (a runaway particle), so the grid stays small
  const double n = static_cast<double>(pos.size());
  double c = cell;
  for (;;) {
    const double cx = std::floor((hi[0] - lo[0]) / c) + 1, cy = std::floor((hi[1] - lo[1]) / c) + 1,
                 cz = periodic ? std::max(1.0, std::floor(lz / c)) : std::floor((hi[2] - lo[2]) / c) + 1;
    if (cx * cy * cz <= 8 * n + 64) break;
    c *= 1.5;
  }
  g.x0 = lo[0];
  g.y0 = lo[1];
  g.inv = 1 / c;
  g.nx = static_cast<int>(std::floor((hi[0] - lo[0]) / c)) + 1;
  g.ny = static_cast<int>(std::floor((hi[1] - lo[1]) / c)) + 1;
  if (periodic) {
    g.z0 = z0;
    g.nz = std::max(1, static_cast<int>(std::floor(lz / c)));
    g.inv = 1 / c;  // x, y use c; z uses lz / nz >= c through the scaled index below
  } else {
    g.z0 = lo[2];
    g.nz = static_cast<int>(std::floor((hi[2] - lo[2]) / c)) + 1;
  }
  return g;
}

void Engine::reorder() {
  if (n_ < 2) return;
  const cells::Grid g = make_grid(pos_, 2 * r_max_ + skin_, false, 0, 0);
  std::vector<int> key(n_), order(n_);
  for (int i = 0; i < n_; ++i) key[i] = g.cell(pos_[i].x, pos_[i].y, pos_[i].z);
  for (int i = 0; i < n_; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  std::vector<int> inv(n_);
  for (int s = 0; s < n_; ++s) inv[order[s]] = s;
  auto permute = [&](auto& v) {
    auto w = v;
    for (int s = 0; s < n_; ++s) w[s] = v[order[s]];
    v.swap(w);
  };
  permute(pos_);
  permute(vel_);
  permute(velp_);
  permute(mass_);
  permute(inv_mass_);
  permute(inv_inertia_);
  permute(budget_);
  permute(last_contact_t_);
  permute(mat_);
  permute(id_);
  permute(active_);
  {
    std::vector<WallSlot> w(slots_.size());
    for (int s = 0; s < n_; ++s)
      std::copy_n(slots_.begin() + static_cast<std::ptrdiff_t>(order[s]) * wall_slots, wall_slots,
                  w.begin() + static_cast<std::ptrdiff_t>(s) * wall_slots);
    slots_.swap(w);
  }
  // renumber the pair list so build_pairs can find the histories
  std::vector<int> new_start(n_ + 1, 0);
  if (!pstart_.empty()) {
    std::vector<std::pair<std::uint64_t, PairState>> moved;
    for (int i = 0; i < n_; ++i)
      for (int k = pstart_[i]; k < pstart_[i + 1]; ++k) {
        if (!pst_[k].touching) continue;
        int a = inv[i], b = inv[pj_[k]];
        PairState st = pst_[k];
        if (a > b) {  // the shear is i's displacement relative to j: swapping the pair flips it
          std::swap(a, b);
          st.sx = -st.sx, st.sy = -st.sy, st.sz = -st.sz;
        }
        moved.emplace_back((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b), st);
      }
    std::sort(moved.begin(), moved.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    pj_.clear();
    pst_.clear();
    for (const auto& [key2, st] : moved) {
      const int a = static_cast<int>(key2 >> 32);
      ++new_start[a + 1];
      pj_.push_back(static_cast<int>(key2 & 0xffffffffu));
      pst_.push_back(st);
    }
    for (int i = 0; i < n_; ++i) new_start[i + 1] += new_start[i];
    pstart_.swap(new_start);
  }
}

void Engine::build_pairs(const std::vector<std::pair<std::uint64_t, PairState>>& old) {
  // old histories bucketed by i
  std::vector<int>& ob = scr_.ob;
  ob.assign(n_ + 1, 0);
  for (const auto& o : old) ++ob[(o.first >> 32) + 1];
  for (int i = 0; i < n_; ++i) ob[i + 1] += ob[i];
  std::vector<int>& oj = scr_.oj;
  oj.resize(old.size());
  std::vector<const PairState*>& os = scr_.os;
  os.resize(old.size());
  {
    std::vector<int>& fill = scr_.fill;
    fill.assign(ob.begin(), ob.end() - 1);
    for (const auto& o : old) {
      const int i = static_cast<int>(o.first >> 32);
      oj[fill[i]] = static_cast<int>(o.first & 0xffffffffu);
      os[fill[i]++] = &o.second;
    }
  }
  const double cut = 2 * r_max_ + skin_;
  const cells::Grid g = make_grid(pos_, cut, periodic_, period_z0_, period_len_);
  const int nc = g.nx * g.ny * g.nz;
  std::vector<int>& cstart = scr_.cstart;
  cstart.assign(nc + 1, 0);
  std::vector<int>& cidx = scr_.cidx;
  cidx.resize(n_);
  std::vector<int>& cell_of = scr_.cell_of;
  cell_of.resize(n_);
  const double zinv = periodic_ ? g.nz / period_len_ : g.inv;
  auto cell_of_pos = [&](const Pos& p) {
    const int cx = std::clamp(static_cast<int>((p.x - g.x0) * g.inv), 0, g.nx - 1);
    const int cy = std::clamp(static_cast<int>((p.y - g.y0) * g.inv), 0, g.ny - 1);
    const int cz = std::clamp(static_cast<int>((p.z - g.z0) * zinv), 0, g.nz - 1);
    return std::array<int, 3>{cx, cy, cz};
  };
  for (int i = 0; i < n_; ++i) {
    const auto c = cell_of_pos(pos_[i]);
    cell_of[i] = (c[2] * g.ny + c[1]) * g.nx + c[0];
    ++cstart[cell_of[i] + 1];
  }
  for (int c = 0; c < nc; ++c) cstart[c + 1] += cstart[c];
  {
    std::vector<int>& fill = scr_.fill;
    fill.assign(cstart.begin(), cstart.end() - 1);
    for (int i = 0; i < n_; ++i) cidx[fill[cell_of[i]]++] = i;
  }
  std::vector<int>& new_start = scr_.new_start;
  new_start.assign(n_ + 1, 0);
  std::vector<int>& new_j = scr_.new_j;
  new_j.clear();
  std::vector<PairState>& new_st = scr_.new_st;
  new_st.clear();
  // z neighbours: -1, 0, +1; in a periodic slice of only 1 or 2 cells the wrapped neighbours coincide with the
  // cell itself or with each other, so each cell is visited once (a pair must be found exactly once).
  int dz_lo = -1, dz_hi = 1;
  if (periodic_ && g.nz == 1) dz_lo = dz_hi = 0;
  if (periodic_ && g.nz == 2) dz_lo = 0;
  const double L = period_len_;
  for (int i = 0; i < n_; ++i) {
    const Pos& p = pos_[i];
    const auto c = cell_of_pos(p);
    for (int dz = dz_lo; dz <= dz_hi; ++dz) {
      int cz = c[2] + dz;
      if (periodic_) {
        cz = (cz + g.nz) % g.nz;
      } else if (cz < 0 || cz >= g.nz) {
        continue;
      }
      for (int dy = -1; dy <= 1; ++dy) {
        const int cy = c[1] + dy;
        if (cy < 0 || cy >= g.ny) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = c[0] + dx;
          if (cx < 0 || cx >= g.nx) continue;
          const int cc = (cz * g.ny + cy) * g.nx + cx;
          for (int k = cstart[cc]; k < cstart[cc + 1]; ++k) {
            const int j = cidx[k];
            if (j <= i) continue;
            const Pos& q = pos_[j];
            double ddz = p.z - q.z;
            if (periodic_) ddz -= L * std::nearbyint(ddz / L);
            const double ddx = p.x - q.x, ddy = p.y - q.y, rc = p.r + q.r + skin_;
            if (ddx * ddx + ddy * ddy + ddz * ddz >= rc * rc) continue;
            new_j.push_back(j);
            PairState st{};
            for (int o = ob[i]; o < ob[i + 1]; ++o)
              if (oj[o] == j) {
                st = *os[o];
                break;
              }
            new_st.push_back(st);
          }
        }
      }
    }
    new_start[i + 1] = static_cast<int>(new_j.size());
  }
  // a touching pair always stays within the cutoff, so every history has found its place
  pstart_.swap(new_start);
  pj_.swap(new_j);
  pst_.swap(new_st);
  ptouch_.resize(pst_.size());
  int most = 0;
  for (int i = 0; i < n_; ++i) most = std::max(most, pstart_[i + 1] - pstart_[i]);
  for (std::size_t k = 0; k < pst_.size(); ++k) ptouch_[k] = pst_[k].touching ? 1 : 0;
  act_.resize(threads_);
  for (auto& a : act_)
    if (static_cast<int>(a.size()) < most) a.resize(most);
  // balance the threads by pair count
  thread_begin_.assign(threads_ + 1, n_);
  thread_begin_[0] = 0;
  const double total = static_cast<double>(pj_.size()) + n_;
  int t = 1;
  for (int i = 0; i < n_ && t < threads_; ++i)
    if (static_cast<double>(pstart_[i] + i) >= total * t / threads_) thread_begin_[t++] = i;
}

// ---------------------------------------------------------------- forces
template <bool Hertz, bool Roll, bool Periodic>
void Engine::pair_forces(int t, StepAcc& acc) {
  std::vector<FT>& F = fbuf_[t];
  std::vector<int>& C = cbuf_[t];
  const double dt = dt_, L = period_len_, invL = Periodic ? 1 / period_len_ : 0;
  const double lim = settings_.overlap_limit_fraction;
  const double now = abs_time(), t0 = window_start_time();
  double d_nd = 0, d_td = 0, d_sf = 0, d_rf = 0, elastic = 0;
  int contacts = 0, begun = 0;
  const Pos* P = pos_.data();
  const Vel* V = vel_.data();
  const Vel* U = velp_.data();
  std::uint8_t* ptouch = ptouch_.data();
  int* act = act_[t].data();
  for (int i = thread_begin_[t]; i < thread_begin_[t + 1]; ++i) {
    const Pos pi = P[i];
    const Vel vi = V[i];
    const Vel ui = U[i];
    const double mi = mass_[i];
    const int mati = mat_[i] * nm_;
    FT fi = F[i];
    int ci = 0;
    // pass 1, branch-free: the pairs that touch now or touched last step (whether a neighbour touches is a coin
    // toss the branch predictor loses; the compacted list is then processed with predictable branches)
    int na = 0;
    const int k0 = pstart_[i], k1 = pstart_[i + 1];
    for (int k = k0; k < k1; ++k) {
      const Pos& pj = P[pj_[k]];
      const double dx = pi.x - pj.x, dy = pi.y - pj.y;
      double dz = pi.z - pj.z;
      if constexpr (Periodic) dz -= L * std::nearbyint(dz * invL);
      const double rs = pi.r + pj.r;
      act[na] = k;
      na += (dx * dx + dy * dy + dz * dz < rs * rs) | ptouch[k];
    }
    for (int a = 0; a < na; ++a) {
      const int k = act[a];
      const int j = pj_[k];
      const Pos& pj = P[j];
      const double dx = pi.x - pj.x, dy = pi.y - pj.y;
      double dz = pi.z - pj.z;
      if constexpr (Periodic) dz -= L * std::nearbyint(dz * invL);
      const double d2 = dx * dx + dy * dy + dz * dz, rs = pi.r + pj.r;
      PairState& st = pst_[k];
      if (d2 >= rs * rs) {
        ptouch[k] = 0;
        if (st.touching) {
          // contact over: leftover tangential spring energy is lost with it
          st.diss += st.ut;
          d_sf += st.ut;
          if (measuring_) {
            Collision c{PairKind::ball_ball, -1, std::min(id_[i], id_[j]), std::max(id_[i], id_[j]),
                        static_cast<float>(st.t_begin - t0), static_cast<float>(now - st.t_begin),
                        static_cast<float>(st.diss), st.fmax};
            acc.ended.push_back(c);
          }
          st = PairState{};
        }
        continue;
      }
      const double d = std::sqrt(d2), invd = 1 / d;
      LawIn in;
      in.nx = dx * invd, in.ny = dy * invd, in.nz = dz * invd;
      in.delta = rs - d;
      if (in.delta > lim * std::min(pi.r, pj.r)) acc.error(1, std::min(i, j), in.delta / std::min(pi.r, pj.r));
      if (!st.touching) {
        st = PairState{};
        st.touching = 1;
        ptouch[k] = 1;
        st.t_begin = now;
        ++begun;
      }
      const Vel& vj = V[j];
      const double mj = mass_[j];
      {  // R* = ri rj / (ri + rj), m* = mi mj / (mi + mj) with one division
        const double ms = mi + mj, inv = 1 / (rs * ms);
        in.reff = pi.r * pj.r * ms * inv;
        in.meff = mi * mj * rs * inv;
      }
      // contact point at the middle of the overlap: arms a_i = -(r_i - d/2) n, a_j = (r_j - d/2) n
      const double ai = pi.r - 0.5 * in.delta, aj = pj.r - 0.5 * in.delta;
      const double wx = ai * vi.wx + aj * vj.wx, wy = ai * vi.wy + aj * vj.wy, wz = ai * vi.wz + aj * vj.wz;
      in.vrx = vi.vx - vj.vx - (wy * in.nz - wz * in.ny);
      in.vry = vi.vy - vj.vy - (wz * in.nx - wx * in.nz);
      in.vrz = vi.vz - vj.vz - (wx * in.ny - wy * in.nx);
      in.wrx = vi.wx - vj.wx, in.wry = vi.wy - vj.wy, in.wrz = vi.wz - vj.wz;
      {
        const Vel& uj = U[j];
        const double qx = ai * ui.wx + aj * uj.wx, qy = ai * ui.wy + aj * uj.wy, qz = ai * ui.wz + aj * uj.wz;
        in.vfx = ui.vx - uj.vx - (qy * in.nz - qz * in.ny);
        in.vfy = ui.vy - uj.vy - (qz * in.nx - qx * in.nz);
        in.vfz = ui.vz - uj.vz - (qx * in.ny - qy * in.nx);
        in.wfx = ui.wx - uj.wx, in.wfy = ui.wy - uj.wy, in.wfz = ui.wz - uj.wz;
      }
      LawOut o;
      contact_law<Hertz, Roll>(pc_[mati + mat_[j]], in, st.sx, st.sy, st.sz, st.ut, dt, o);
      // torques: a_i x F = -(r_i - d/2) n x F (the same sign for j, with its own arm)
      const double cx = in.ny * o.fz - in.nz * o.fy, cy = in.nz * o.fx - in.nx * o.fz, cz = in.nx * o.fy - in.ny * o.fx;
      fi.fx += o.fx, fi.fy += o.fy, fi.fz += o.fz;
      fi.tx += -ai * cx + o.mx, fi.ty += -ai * cy + o.my, fi.tz += -ai * cz + o.mz;
      FT& fj = F[j];
      fj.fx -= o.fx, fj.fy -= o.fy, fj.fz -= o.fz;
      fj.tx += -aj * cx - o.mx, fj.ty += -aj * cy - o.my, fj.tz += -aj * cz - o.mz;
      ++ci;
      ++C[j];
      const double dsum = o.d_nd + o.d_td + o.d_sf + o.d_rf;
      d_nd += o.d_nd, d_td += o.d_td, d_sf += o.d_sf, d_rf += o.d_rf;
      elastic += o.u_n + st.ut;
      st.diss += dsum;
      st.fn = static_cast<float>(o.fn);
      st.ft = static_cast<float>(o.ft2);
      st.fmax = std::max(st.fmax, st.fn);
    }
    F[i] = fi;
    C[i] += ci;
    contacts += ci;
  }
  constexpr int bb = static_cast<int>(PairKind::ball_ball);
  acc.diss[0][bb] += d_nd, acc.diss[1][bb] += d_td, acc.diss[2][bb] += d_sf, acc.diss[3][bb] += d_rf;
  acc.elastic += elastic;
  acc.contacts_bb += contacts;
  acc.begun[bb] += begun;
}

void Engine::end_wall_slot(int i, WallSlot& s, StepAcc& acc) {
  const int kind = s.kind + 1;
  s.diss += s.ut;
  acc.diss[2][kind] += s.ut;
  if (s.kind == slot_lifter && s.index >= 0 && s.index < lifters_) acc.lifter_diss[s.index] += s.ut;
  if (measuring_) {
    const double now = abs_time();
    Collision c{static_cast<PairKind>(kind), s.index, id_[i], -1, static_cast<float>(s.t_begin - window_start_time()),
                static_cast<float>(now - s.t_begin), static_cast<float>(s.diss), s.fmax};
    acc.ended.push_back(c);
  }
  s.kind = slot_free;
}

template <bool Hertz, bool Roll>
void Engine::wall_contact(int i, int kind, int index, double gap, double nx, double ny, double nz, const Pos& p,
                          const Vel& v, StepAcc& acc, FT& f) {
  WallSlot* sl = &slots_[static_cast<std::size_t>(i) * wall_slots];
  // the history of this wall feature: same wall and index, the most similar normal
  int best = -1, free_k = -1;
  double best_dot = 0.3;
  for (int k = 0; k < wall_slots; ++k) {
    if (sl[k].kind == slot_free) {
      if (free_k < 0) free_k = k;
      continue;
    }
    if (sl[k].seen || sl[k].kind != kind || sl[k].index != index) continue;
    const double dot = sl[k].nx * nx + sl[k].ny * ny + sl[k].nz * nz;
    if (dot > best_dot) best_dot = dot, best = k;
  }
  const int pk = kind + 1;
  if (best < 0) {
    if (free_k < 0) {
      acc.error(2, i, wall_slots + 1);
      return;
    }
    best = free_k;
    WallSlot& s = sl[best];
    s = WallSlot{};
    s.kind = static_cast<std::int8_t>(kind);
    s.index = static_cast<std::int16_t>(index);
    s.t_begin = abs_time();
    ++acc.begun[pk];
  }
  WallSlot& s = sl[best];
  s.seen = true;
  s.nx = nx, s.ny = ny, s.nz = nz;
  LawIn in;
  in.nx = nx, in.ny = ny, in.nz = nz;
  in.delta = p.r - gap;
  if (in.delta > settings_.overlap_limit_fraction * p.r) acc.error(1, i, in.delta / p.r);
  in.reff = p.r;
  in.meff = mass_[i];
  const double a = p.r - 0.5 * in.delta;
  const double cpx = p.x - a * nx, cpy = p.y - a * ny;  // contact point (its z does not enter)
  const bool moving = kind != slot_plane;
  const double w = moving ? omega_ : 0;
  // wall surface velocity omega ez x r_c (core/frame.hpp)
  const double vwx = -w * cpy, vwy = w * cpx;
  in.vrx = v.vx - a * (v.wy * nz - v.wz * ny) - vwx;
  in.vry = v.vy - a * (v.wz * nx - v.wx * nz) - vwy;
  in.vrz = v.vz - a * (v.wx * ny - v.wy * nx);
  in.wrx = v.wx, in.wry = v.wy, in.wrz = v.wz - w;
  const Vel& u = velp_[i];
  in.vfx = u.vx - a * (u.wy * nz - u.wz * ny) - vwx;
  in.vfy = u.vy - a * (u.wz * nx - u.wx * nz) - vwy;
  in.vfz = u.vz - a * (u.wx * ny - u.wy * nx);
  in.wfx = u.wx, in.wfy = u.wy, in.wfz = u.wz - w;
  const int mat = kind == slot_plane ? scene_.planes[index].material : mill_mat_[kind];
  LawOut o;
  contact_law<Hertz, Roll>(pc_[mat_[i] * nm_ + mat], in, s.sx, s.sy, s.sz, s.ut, dt_, o);
  const double cx = ny * o.fz - nz * o.fy, cy = nz * o.fx - nx * o.fz, cz = nx * o.fy - ny * o.fx;
  f.fx += o.fx, f.fy += o.fy, f.fz += o.fz;
  f.tx += -a * cx + o.mx, f.ty += -a * cy + o.my, f.tz += -a * cz + o.mz;
  // torque of the wall on the charge about +z (seed 003 eq 5) and the wall's work over the step by its actual
  // displacement R(w dt) r_c - r_c (seed 000 eq 1)
  const double tz = cpx * o.fy - cpy * o.fx + o.mz;
  acc.torque[kind] += tz;
  if (moving) {
    const double ux = cos_d_ * cpx - sin_d_ * cpy, uy = sin_d_ * cpx + cos_d_ * cpy;
    acc.power_work += (o.fx * ux + o.fy * uy) / dt_ + o.mz * w;
  }
  acc.diss[0][pk] += o.d_nd, acc.diss[1][pk] += o.d_td, acc.diss[2][pk] += o.d_sf, acc.diss[3][pk] += o.d_rf;
  acc.elastic += o.u_n + s.ut;
  ++acc.contacts_bw;
  if (kind == slot_lifter && index >= 0 && index < lifters_) {
    acc.lifter_f[3 * index] += o.fx, acc.lifter_f[3 * index + 1] += o.fy, acc.lifter_f[3 * index + 2] += o.fz;
    acc.lifter_diss[index] += o.d_nd + o.d_sf;
  }
  s.diss += o.d_nd + o.d_td + o.d_sf + o.d_rf;
  s.fn = static_cast<float>(o.fn);
  s.ft = static_cast<float>(o.ft2);
  s.fmax = std::max(s.fmax, s.fn);
  ++cwall_[i];
}

template <bool Hertz, bool Roll>
void Engine::wall_forces(int i, StepAcc& acc) {
  FT f{0, 0, 0, 0, 0, 0};
  cwall_[i] = 0;
  WallSlot* sl = &slots_[static_cast<std::size_t>(i) * wall_slots];
  const bool any = active_[i] != 0;
  if (any)
    for (int k = 0; k < wall_slots; ++k) sl[k].seen = false;
  // re-query the walls only when the particle may have come within reach since the last query: it has moved at
  // most |x - x_q| in the lab and the walls at most omega R per second (gap budget b0 = gap - r at the query)
  bool query = false;
  if (wq_) {
    const WallBudget& wb = budget_[i];
    const double b = wb.b0 - omega_ * shell_r_ * dt_ * static_cast<double>(step_ - wb.step);
    if (b <= 0) {
      query = true;
    } else {
      const Pos& q = pos_[i];
      const double ex = q.x - wb.x, ey = q.y - wb.y, ez = q.z - wb.z;
      query = ex * ex + ey * ey + ez * ez >= b * b;
    }
  }
  if (!any && !query && scene_.planes.empty()) {
    fwall_[i] = f;
    return;
  }
  const Pos p = pos_[i];
  const Vel v = vel_[i];
  for (int k = 0; k < static_cast<int>(scene_.planes.size()); ++k) {
    const Plane& pl = scene_.planes[k];
    const Vec3& nn = pl.normal;
    const double gap = (p.x - pl.point_m.x()) * nn.x() + (p.y - pl.point_m.y()) * nn.y() + (p.z - pl.point_m.z()) * nn.z();
    if (gap < p.r) wall_contact<Hertz, Roll>(i, slot_plane, k, gap, nn.x(), nn.y(), nn.z(), p, v, acc, f);
  }
  bool full = query && lifters_ > 0;
  if (full) {
    // lifters out of reach since the last full query (same bound as above): shell and lids suffice
    const WallBudget& wb = budget_[i];
    const double b = wb.lb0 - omega_ * shell_r_ * dt_ * static_cast<double>(step_ - wb.lstep);
    if (b > 0) {
      const double ex = p.x - wb.lx, ey = p.y - wb.ly, ez = p.z - wb.lz;
      full = ex * ex + ey * ey + ez * ez >= b * b;
    }
  }
  if (query && !full) {
    // no lifter within reach: the shell is the cylinder rho = R and the lids the planes z = 0, L
    // (core/frame.hpp), exactly what WallQuery reports away from lifters, and rotation-invariant, so they are
    // evaluated in the lab frame directly
    const double range = p.r + skin_;
    double min_gap = range;
    const double rho = std::sqrt(p.x * p.x + p.y * p.y), gs = shell_r_ - rho;
    min_gap = std::min(min_gap, gs);
    if (gs < p.r) wall_contact<Hertz, Roll>(i, slot_shell, 0, gs, -p.x / rho, -p.y / rho, 0, p, v, acc, f);
    if (!periodic_) {
      const double g0 = p.z, g1 = mill_len_ - p.z;
      min_gap = std::min({min_gap, g0, g1});
      if (g0 < p.r) wall_contact<Hertz, Roll>(i, slot_lid, 0, g0, 0, 0, 1, p, v, acc, f);
      if (g1 < p.r) wall_contact<Hertz, Roll>(i, slot_lid, 1, g1, 0, 0, -1, p, v, acc, f);
    }
    WallBudget& wb = budget_[i];
    wb.x = p.x, wb.y = p.y, wb.z = p.z, wb.b0 = min_gap - p.r, wb.step = step_;
  } else if (query) {
    // mill frame = lab frame rotated by theta: p_mill = R(-theta) p
    double zm = p.z;
    if (periodic_) zm -= period_len_ * std::floor(zm / period_len_);
    const Vec3 pm(cos_t_ * p.x + sin_t_ * p.y, -sin_t_ * p.x + cos_t_ * p.y, zm);
    const double range = p.r + skin_;
    geometry::WallContacts wc;
    wq_->query(pm, range, wc);
    double min_gap = range, min_lifter = range;
    for (const geometry::WallContact& c : wc) {
      min_gap = std::min(min_gap, c.gap_m);
      if (c.kind == geometry::WallKind::lifter) min_lifter = std::min(min_lifter, c.gap_m);
      if (c.gap_m >= p.r) continue;
      const double nx = cos_t_ * c.normal.x() - sin_t_ * c.normal.y(), ny = sin_t_ * c.normal.x() + cos_t_ * c.normal.y();
      wall_contact<Hertz, Roll>(i, static_cast<int>(c.kind), c.index, c.gap_m, nx, ny, c.normal.z(), p, v, acc, f);
    }
    budget_[i] = WallBudget{p.x, p.y, p.z, min_gap - p.r, step_, p.x, p.y, p.z, min_lifter - p.r, step_};
  }
  int active = 0;
  for (int k = 0; k < wall_slots; ++k)
    if (sl[k].kind != slot_free) {
      if (!sl[k].seen) {
        end_wall_slot(i, sl[k], acc);
      } else {
        ++active;
      }
    }
  active_[i] = static_cast<std::uint8_t>(active);
  fwall_[i] = f;
}

// ---------------------------------------------------------------- one step
void Engine::step() {
  if (need_rebuild_) rebuild();
  const double theta = mill_angle();
  cos_t_ = std::cos(theta), sin_t_ = std::sin(theta);
  cos_d_ = std::cos(omega_ * dt_) - 1, sin_d_ = std::sin(omega_ * dt_);
  const int T = threads_;
  const double dt = dt_;
  const Vec3 g = scene_.gravity_m_s2;
  const double now = abs_time();
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    StepAcc& acc = acc_[t];
    acc.clear(lifters_);
    std::fill(fbuf_[t].begin(), fbuf_[t].end(), FT{0, 0, 0, 0, 0, 0});
    std::fill(cbuf_[t].begin(), cbuf_[t].end(), 0);
    if (hertz_) {
      if (roll_) {
        periodic_ ? pair_forces<true, true, true>(t, acc) : pair_forces<true, true, false>(t, acc);
      } else {
        periodic_ ? pair_forces<true, false, true>(t, acc) : pair_forces<true, false, false>(t, acc);
      }
    } else {
      if (roll_) {
        periodic_ ? pair_forces<false, true, true>(t, acc) : pair_forces<false, true, false>(t, acc);
      } else {
        periodic_ ? pair_forces<false, false, true>(t, acc) : pair_forces<false, false, false>(t, acc);
      }
    }
#pragma omp barrier
    // every pair force buffer is complete; walls and the update of particle i touch only particle i
    double ke_t = 0, ke_r = 0, pe = 0, mx = 0, my = 0, md2 = 0;
#pragma omp for schedule(static) nowait
    for (int i = 0; i < n_; ++i) {
      if (hertz_) {
        roll_ ? wall_forces<true, true>(i, acc) : wall_forces<true, false>(i, acc);
      } else {
        roll_ ? wall_forces<false, true>(i, acc) : wall_forces<false, false>(i, acc);
      }
      FT f = fwall_[i];
      int c = cwall_[i];
      for (int b = 0; b < T; ++b) {
        const FT& q = fbuf_[b][i];
        f.fx += q.fx, f.fy += q.fy, f.fz += q.fz, f.tx += q.tx, f.ty += q.ty, f.tz += q.tz;
        c += cbuf_[b][i];
      }
      if (c > 0) last_contact_t_[i] = now;
      const double im = inv_mass_[i], ii = inv_inertia_[i], m = mass_[i];
      Pos& p = pos_[i];
      Vel& v = vel_[i];
      const double ax = f.fx * im + g.x(), ay = f.fy * im + g.y(), az = f.fz * im + g.z();
      const double bx = f.tx * ii, by = f.ty * ii, bz = f.tz * ii;
      // energies at the full step: v_n = v_{n-1/2} + a dt/2 (seed 000 eq 3)
      const double ux = v.vx + 0.5 * dt * ax, uy = v.vy + 0.5 * dt * ay, uz = v.vz + 0.5 * dt * az;
      const double wx = v.wx + 0.5 * dt * bx, wy = v.wy + 0.5 * dt * by, wz = v.wz + 0.5 * dt * bz;
      ke_t += 0.5 * m * (ux * ux + uy * uy + uz * uz);
      ke_r += 0.2 * m * p.r * p.r * (wx * wx + wy * wy + wz * wz);  // I/2 = m r^2 / 5 (solid sphere)
      pe -= m * (g.x() * p.x + g.y() * p.y + g.z() * p.z);
      mx += m * p.x, my += m * p.y;
      // central difference (seed 001 eqs 4-5)
      v.vx += dt * ax, v.vy += dt * ay, v.vz += dt * az;
      v.wx += dt * bx, v.wy += dt * by, v.wz += dt * bz;
      p.x += dt * v.vx, p.y += dt * v.vy, p.z += dt * v.vz;
      Vel& u = velp_[i];
      u = {v.vx + 0.5 * dt * ax, v.vy + 0.5 * dt * ay, v.vz + 0.5 * dt * az,
           v.wx + 0.5 * dt * bx, v.wy + 0.5 * dt * by, v.wz + 0.5 * dt * bz};
      const Vec3& q0 = pos0_[i];
      const double ex = p.x - q0.x(), ey = p.y - q0.y(), ez = p.z - q0.z();
      const double d2 = ex * ex + ey * ey + ez * ez;
      md2 = d2 > md2 ? d2 : md2;  // a NaN shows up in the energies, checked after the step
    }
    acc.ke_t = ke_t, acc.ke_r = ke_r, acc.pe = pe, acc.mx = mx, acc.my = my, acc.max_disp2 = md2;
  }
  // fixed-order reduction over threads
  StepAcc& s = total_;
  s.clear(lifters_);
  for (int t = 0; t < T; ++t) {
    const StepAcc& a = acc_[t];
    for (int m = 0; m < mechanism_count; ++m)
      for (int k = 0; k < pair_kind_count; ++k) s.diss[m][k] += a.diss[m][k];
    for (int w = 0; w < 4; ++w) s.torque[w] += a.torque[w];
    s.power_work += a.power_work;
    s.elastic += a.elastic;
    s.contacts_bb += a.contacts_bb;
    s.contacts_bw += a.contacts_bw;
    for (int k = 0; k < pair_kind_count; ++k) s.begun[k] += a.begun[k];
    for (int l = 0; l < 3 * lifters_; ++l) s.lifter_f[l] += a.lifter_f[l];
    for (int l = 0; l < lifters_; ++l) s.lifter_diss[l] += a.lifter_diss[l];
    s.ke_t += a.ke_t, s.ke_r += a.ke_r, s.pe += a.pe, s.mx += a.mx, s.my += a.my;
    s.max_disp2 = std::max(s.max_disp2, a.max_disp2);
    if (a.err_kind && a.err_particle < s.err_particle) s.error(a.err_kind, a.err_particle, a.err_value);
    for (const Collision& c : a.ended) finish_collision(c);
  }
  check_step(s);
  ++step_;
  if (!(s.max_disp2 <= 0.25 * skin_ * skin_)) need_rebuild_ = true;
}

void Engine::check_step(const StepAcc& s) {
  if (s.err_kind == 1)
    fail("overlap of " + fmt_g(100 * s.err_value) + " % of the smaller radius exceeds overlap_limit_fraction = " +
             fmt_g(100 * settings_.overlap_limit_fraction) + " %",
         s.err_particle,
         "stiffen the materials (larger youngs_modulus_Pa / kn_N_m), lower the impact speeds, or raise "
         "overlap_limit_fraction if such overlaps are acceptable");
  if (s.err_kind == 2)
    fail("a particle touches more than " + std::to_string(wall_slots) + " wall features at once", s.err_particle,
         "check the lifter geometry for narrow gaps smaller than a ball");
  if (!std::isfinite(s.ke_t + s.ke_r) || !(s.max_disp2 == s.max_disp2)) {
    int bad = -1;
    for (int i = 0; i < n_ && bad < 0; ++i) {
      const Pos& p = pos_[i];
      const Vel& v = vel_[i];
      if (!std::isfinite(p.x + p.y + p.z + v.vx + v.vy + v.vz + v.wx + v.wy + v.wz)) bad = i;
    }
    fail("non-finite (NaN or infinite) particle state", bad,
         "reduce timestep_fraction (or timestep_s) or soften the materials; check the inputs for NaN");
  }
}

void Engine::finish_collision(const Collision& c) {
  EnergyHistogram& h = rec_.collision_energy;
  auto& counts = h.counts[static_cast<int>(c.kind)];
  int bin = 0;
  if (c.dissipated_J > h.lo_J)
    bin = static_cast<int>(std::floor(std::log10(c.dissipated_J / h.lo_J) * h.bins_per_decade));
  if (static_cast<int>(counts.size()) <= bin) counts.resize(bin + 1, 0);
  ++counts[bin];
  if (!settings_.record_collisions) return;
  if (rec_.collisions.size() < settings_.max_collision_records) {
    rec_.collisions.push_back(c);
  } else {
    rec_.collisions_truncated = true;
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
  for (std::size_t k = 0; k < pst_.size(); ++k)
    if (pst_[k].touching) offer(rec_.forces_ball_ball, std::abs(pst_[k].fn), std::sqrt(pst_[k].ft));
  for (const WallSlot& s : slots_)
    if (s.kind != slot_free) offer(rec_.forces_ball_wall, std::abs(s.fn), std::sqrt(s.ft));
}

void Engine::take_snapshot(std::vector<Snapshot>& into) {
  Snapshot snap;
  snap.time_s = window_time();
  snap.mill_angle_rad = mill_angle();
  snap.particles.resize(n_);
  for (int s = 0; s < n_; ++s) {
    const Pos& p = pos_[s];
    const Vel& v = vel_[s];
    const double since = abs_time() - last_contact_t_[s];
    ParticleState& q = snap.particles[id_[s]];
    q = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z), static_cast<float>(v.vx),
         static_cast<float>(v.vy), static_cast<float>(v.vz), static_cast<float>(v.wx), static_cast<float>(v.wy),
         static_cast<float>(v.wz), static_cast<float>(p.r),
         std::isfinite(since) ? static_cast<float>(std::max(0.0, since - dt_)) : std::numeric_limits<float>::infinity(),
         static_cast<std::int16_t>(mat_[s]), since <= dt_ * 1.5};
  }
  into.push_back(std::move(snap));
}

void Engine::take_sample(const StepAcc& s) {
  if (settings_.record_time_series && sample_.time > 0) {
    Sample q;
    const double it = 1 / sample_.time;
    q.time_s = window_time();
    q.torque_N_m = sample_.torque * it;
    q.power_W = omega_ * q.torque_N_m;
    q.power_work_W = sample_.power_work * it;
    q.kinetic_energy_J = s.ke_t + s.ke_r;
    q.rotational_energy_J = s.ke_r;
    q.potential_energy_J = s.pe;
    q.dissipation_W = sample_.diss * it;
    q.contacts_ball_ball = s.contacts_bb;
    q.contacts_ball_wall = s.contacts_bw;
    q.collisions_begun = static_cast<int>(sample_.begun);
    q.x_cm_m = s.mx / rec_.charge_mass_kg;
    q.y_cm_m = s.my / rec_.charge_mass_kg;
    rec_.samples.push_back(q);
  }
  offer_forces();
  if (settings_.snapshot_every_samples > 0 && samples_taken_ % settings_.snapshot_every_samples == 0) take_snapshot(rec_.snapshots);
  ++samples_taken_;
  sample_ = Integrals{};
}

// ---------------------------------------------------------------- the run
RunRecord Engine::run(const Progress* progress) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_report = t0;
  rec_.timestep_s = dt_;
  rec_.particles = n_;
  rec_.threads = threads_;
  const double omega = scene_.mill_speed_rad_s;
  const bool rotating = omega > 0;
  const double period = rotating ? 2 * core::pi / omega : 0;
  const bool settle = !scene_.media.empty() || settings_.settle_given_particles;
  const std::int64_t settle_cap = static_cast<std::int64_t>(std::ceil(settings_.settle_max_s / dt_));
  const std::int64_t settle_min = static_cast<std::int64_t>(std::ceil(settings_.settle_min_s / dt_));
  const double spin_len = rotating ? settings_.spinup_revolutions * period : settings_.spinup_s;
  const double window_len = rotating ? settings_.measured_revolutions * period : settings_.measured_s;
  const std::int64_t spin_steps = static_cast<std::int64_t>(std::llround(spin_len / dt_));
  const std::int64_t window_steps = static_cast<std::int64_t>(std::llround(window_len / dt_));
  const int nb = rotating ? std::max(1, static_cast<int>(std::llround(settings_.measured_revolutions))) : settings_.batches;
  const std::int64_t sample_every =
      rotating ? std::max<std::int64_t>(1, std::llround(period / settings_.samples_per_revolution / dt_))
               : (settings_.sample_interval_s > 0 ? std::max<std::int64_t>(1, std::llround(settings_.sample_interval_s / dt_)) : 1);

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
  omega_ = 0;
  spin_start_step_ = 0;
  window_start_step_ = 0;
  if (settle) {
    phase_ = Phase::settle;
    for (std::int64_t k = 0;; ++k) {
      step();
      if (k >= settle_min && k % 100 == 0 && (total_.ke_t + total_.ke_r) / std::max(1, n_) < settings_.settle_kinetic_energy_per_particle_J)
        break;
      if (k >= settle_cap) {
        std::ostringstream s;
        s << "DEM run failed: the charge did not settle within settle_max_s = " << settings_.settle_max_s
          << " s (kinetic energy per particle " << fmt_g((total_.ke_t + total_.ke_r) / std::max(1, n_)) << " J, threshold "
          << settings_.settle_kinetic_energy_per_particle_J << " J; step " << step_ << ", time step " << fmt_g(dt_)
          << " s). Likely fix: lower the restitution, raise settle_max_s or settle_kinetic_energy_per_particle_J";
        throw core::RunError(s.str());
      }
      if ((k & 255) == 0) report("settle", static_cast<double>(k) * dt_, settings_.settle_max_s, static_cast<double>(spin_steps + window_steps));
    }
    rec_.settle_time_s = dt_ * static_cast<double>(step_);
  }
  // --- spin up (discarded)
  phase_ = Phase::spinup;
  omega_ = omega;
  spin_start_step_ = step_;
  for (std::int64_t k = 0; k < spin_steps; ++k) {
    step();
    if ((k & 255) == 0)
      report("spinup", rotating ? static_cast<double>(k) * dt_ / period : static_cast<double>(k) * dt_,
             rotating ? settings_.spinup_revolutions : spin_len, static_cast<double>(spin_steps - k + window_steps));
  }
  rec_.spinup_time_s = dt_ * static_cast<double>(spin_steps);
  // --- measured window
  phase_ = Phase::measure;
  measuring_ = true;
  window_start_step_ = step_;
  const auto tw0 = clock::now();
  DissipationTable diss{};
  double work = 0;
  bool first = true;
  std::int64_t batch_end = window_steps / nb;
  int batch_k = 0;
  std::array<std::uint64_t, pair_kind_count> begun{};
  // Picture frames: frame j of N follows window step W - S + round((j + 1) S / N), W the window's steps and S one
  // revolution's (or W if the window is shorter), so the N frames split the last revolution evenly, the last at the end.
  const std::int64_t frame_span = rotating ? std::min<std::int64_t>(window_steps, std::llround(period / dt_)) : window_steps;
  std::vector<std::int64_t> frame_steps;
  for (int j = 0; j < settings_.final_revolution_frames; ++j)
    frame_steps.push_back(std::max<std::int64_t>(1, window_steps - frame_span + std::llround(static_cast<double>(frame_span) * (j + 1) /
                                                                                           settings_.final_revolution_frames)));
  std::size_t next_frame = 0;
  for (std::int64_t k = 0; k < window_steps; ++k) {
    step();
    const StepAcc& s = total_;
    if (first) {
      mech_start_ = s.ke_t + s.ke_r + s.pe + s.elastic;
      first = false;
    }
    double dsum = 0;
    for (int m = 0; m < mechanism_count; ++m)
      for (int q = 0; q < pair_kind_count; ++q) diss[m][q] += s.diss[m][q], dsum += s.diss[m][q];
    for (int q = 0; q < pair_kind_count; ++q) begun[q] += static_cast<std::uint64_t>(s.begun[q]);
    const double torque = s.torque[0] + s.torque[1] + s.torque[2] + s.torque[3];
    work += s.power_work * dt_;
    for (Integrals* in : {&batch_, &sample_}) {
      in->torque += torque * dt_;
      for (int w = 0; w < 4; ++w) in->torque_w[w] += s.torque[w] * dt_;
      in->power_work += s.power_work * dt_;
      in->ke += (s.ke_t + s.ke_r) * dt_;
      in->ke_r += s.ke_r * dt_;
      in->diss += dsum;
      in->cbb += s.contacts_bb * dt_;
      in->cbw += s.contacts_bw * dt_;
      in->xcm += s.mx / rec_.charge_mass_kg * dt_;
      in->ycm += s.my / rec_.charge_mass_kg * dt_;
      in->time += dt_;
    }
    for (int q = 0; q < pair_kind_count; ++q) sample_.begun += s.begun[q];
    for (int l = 0; l < lifters_; ++l) {
      const double fx = s.lifter_f[3 * l], fy = s.lifter_f[3 * l + 1], fz = s.lifter_f[3 * l + 2];
      const double fm = std::sqrt(fx * fx + fy * fy + fz * fz);
      lifter_mean_f_[l] += fm * dt_;
      lifter_peak_f_[l] = std::max(lifter_peak_f_[l], fm);
      lifter_diss_[l] += s.lifter_diss[l];
    }
    if ((k + 1) % sample_every == 0) take_sample(s);
    for (; next_frame < frame_steps.size() && frame_steps[next_frame] == k + 1; ++next_frame) take_snapshot(rec_.frames);
    if (k + 1 == batch_end || k + 1 == window_steps) {
      batches_.push_back(batch_);
      batch_ = Integrals{};
      ++batch_k;
      batch_end = (batch_k + 1 == nb) ? window_steps : window_steps * (batch_k + 1) / nb;
    }
    if ((k & 255) == 0)
      report("measure", rotating ? static_cast<double>(k) * dt_ / period : static_cast<double>(k) * dt_,
             rotating ? settings_.measured_revolutions : window_len, static_cast<double>(window_steps - k));
  }
  const auto t1 = clock::now();
  // --- summary
  const double T = dt_ * static_cast<double>(window_steps);
  rec_.measured_time_s = T;
  rec_.measured_steps = window_steps;
  rec_.steps = step_;
  rec_.mill_speed_rad_s = omega;
  rec_.wall_seconds = std::chrono::duration<double>(t1 - t0).count();
  rec_.measured_wall_seconds = std::chrono::duration<double>(t1 - tw0).count();
  rec_.particle_steps_per_second = static_cast<double>(n_) * static_cast<double>(step_) / std::max(1e-12, rec_.wall_seconds);
  rec_.neighbour_rebuilds = rebuilds_;
  auto est = [&](auto get) {
    std::vector<double> v;
    for (const Integrals& b : batches_)
      if (b.time > 0) v.push_back(get(b) / b.time);
    return batch_means(v);
  };
  rec_.torque_N_m = est([](const Integrals& b) { return b.torque; });
  for (int w = 0; w < 4; ++w) rec_.torque_by_wall_N_m[w] = est([w](const Integrals& b) { return b.torque_w[w]; });
  rec_.net_power_W = est([omega](const Integrals& b) { return omega * b.torque; });
  rec_.net_power_work_W = est([](const Integrals& b) { return b.power_work; });
  rec_.kinetic_energy_J = est([](const Integrals& b) { return b.ke; });
  rec_.rotational_energy_J = est([](const Integrals& b) { return b.ke_r; });
  rec_.translational_energy_J = est([](const Integrals& b) { return b.ke - b.ke_r; });
  rec_.dissipation_W = est([](const Integrals& b) { return b.diss; });
  rec_.contacts_ball_ball = est([](const Integrals& b) { return b.cbb; });
  rec_.contacts_ball_wall = est([](const Integrals& b) { return b.cbw; });
  rec_.x_cm_m = est([](const Integrals& b) { return b.xcm; });
  rec_.y_cm_m = est([](const Integrals& b) { return b.ycm; });
  rec_.dissipated_J = diss;
  rec_.wall_work_J = work;
  double dtot = 0;
  for (const auto& row : diss)
    for (double x : row) dtot += x;
  rec_.dissipated_total_J = dtot;
  // mechanical energy at the end of the window (state after the last step, evaluated by one more force pass
  // would change the run; the last step's values lag by one step, negligible over a window)
  rec_.delta_mechanical_energy_J = (total_.ke_t + total_.ke_r + total_.pe + total_.elastic) - mech_start_;
  rec_.energy_balance_error =
      work != 0 ? (work - dtot - rec_.delta_mechanical_energy_J) / std::abs(work) : 0;
  rec_.collisions_begun = begun;
  std::uint64_t nbeg = 0;
  for (auto b : begun) nbeg += b;
  rec_.collisions_per_s = T > 0 ? static_cast<double>(nbeg) / T : 0;
  rec_.lifter_loads.resize(lifters_);
  for (int l = 0; l < lifters_; ++l) {
    rec_.lifter_loads[l].mean_force_N = T > 0 ? lifter_mean_f_[l] / T : 0;
    rec_.lifter_loads[l].peak_force_N = lifter_peak_f_[l];
    rec_.lifter_loads[l].impact_energy_J = lifter_diss_[l];
    rec_.lifter_loads[l].impact_power_W = T > 0 ? lifter_diss_[l] / T : 0;
  }
  rec_.bytes_per_particle = sizeof(Pos) + 2 * sizeof(Vel) + 4 * sizeof(double) + sizeof(WallBudget) + 2 * sizeof(int) + sizeof(Vec3) +
                            wall_slots * sizeof(WallSlot) + threads_ * (sizeof(FT) + sizeof(int)) + sizeof(FT) + sizeof(int);
  rec_.contact_bytes = pj_.capacity() * sizeof(int) + pst_.capacity() * sizeof(PairState) + pstart_.capacity() * sizeof(int);
  rec_.final_particles.resize(n_);
  for (int s = 0; s < n_; ++s) {
    Particle& q = rec_.final_particles[id_[s]];
    q.radius_m = pos_[s].r;
    q.material = mat_[s];
    q.position_m = Vec3(pos_[s].x, pos_[s].y, pos_[s].z);
    q.velocity_m_s = Vec3(vel_[s].vx, vel_[s].vy, vel_[s].vz);
    q.angular_velocity_rad_s = Vec3(vel_[s].wx, vel_[s].wy, vel_[s].wz);
  }
  rec_.final_time_s = dt_ * static_cast<double>(step_);
  rec_.final_mill_angle_rad = mill_angle();
  if (rotating) rec_.final_mill_angle_rad = std::fmod(rec_.final_mill_angle_rad, 2 * core::pi);
  return std::move(rec_);
}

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
  if (scene.mill) used_any[scene.mill->shell_material] = used_any[scene.mill->lifter_material] = used_any[scene.mill->lid_material] = true;
  for (const Plane& pl : scene.planes) used_any[pl.material] = true;
  double k_max = 0;
  for (std::size_t a = 0; a < used.size(); ++a)
    for (std::size_t b = 0; b < used_any.size(); ++b)
      if (used[a] && used_any[b]) {
        const PairConst c = make_pair(scene.materials[a], scene.materials[b]);
        k_max = std::max({k_max, c.kn_lin, c.ks_lin});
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

RunRecord simulate(const Scene& scene, const Settings& settings, std::uint64_t seed, const Progress* progress) {
  std::vector<std::string> problems = scene.problems();
  for (std::string& s : settings.problems()) problems.push_back("settings: " + s);
  if (!problems.empty()) throw core::InputError(problems);
  std::vector<Particle> parts = all_particles(scene, seed);
  const double dt = timestep_for(scene, settings, parts);
  Engine engine(scene, settings, std::move(parts), dt, seed);
  RunRecord r = engine.run(progress);
  if (std::holds_alternative<HertzMindlin>(scene.contact) && r.particles > 0) r.rayleigh_time_s = rayleigh_min(scene, r.final_particles);
  return r;
}

}  // namespace liftopt::dem
