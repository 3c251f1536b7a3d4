// Throughput of the DEM kernel: particle-steps per second on the 590-ball lab mill of seed 000 and on a mill of
// 10,000 balls, on 1 and 2 threads, plus memory per particle. A plain program printing figures (not a test).
//   bench_dem            both mills, 1 and 2 threads
//   bench_dem lab 1      one case (lab, big, cross, linear)
//   cross                configs/tehran_lab_mill.toml as bench/liggghts/cross_check.sh runs it: Hertz-Mindlin,
//                        E = 1e8 Pa, rolling friction, 4 x 4 mm lifters, dt 20 % Rayleigh (4.33e-5 s)
//   cross6               the same with the config's own 6 mm lifters: the lab-mill case of the cross-check
//   linear               configs/tehran_lab_mill.toml as `liftopt evaluate` runs it (linear, Table 4, 6 mm lifters)
// CPU seconds (std::clock, this process) are printed beside wall seconds: the machine is shared, and on one
// thread particle-steps per CPU second is the figure that does not depend on what else runs.
//   bench_dem dtcheck [REVS]  net power at the default time step against half of it (REVS measured revolutions, 3)
//   bench_dem industrial [THREADS] [REVS] [SPINUP]
//                        configs/industrial_ball_mill.toml as `liftopt evaluate` runs it, through the config
//                        reader; REVS measured revolutions (default: the config's), spin-up as the config says;
//                        SPINUP revolutions of spin-up instead of the config's (a short cost measurement of the
//                        settled charge: a thread profile in minutes on a shared machine, not a figure)
//   bench_dem scale [THREADS]  the same mill with about 10^3 (a 0.19 m slice at 4 % filling), 10^4 (as shipped)
//                        and 10^5 balls (a 2.56 m slice), settling only settle_min_s, 0.05 revolution of spin-up and 0.05 measured:
//                        cost per particle-step against the particle count
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <cstring>
#include <string>

#include "app/config.hpp"
#include "core/units.hpp"
#include "dem/simulate.hpp"
#include "study/mill_case.hpp"

using namespace liftopt;

namespace {

// Glass balls and a Plexiglas shell (seed 000). E is softened from ~60 GPa (glass) to 1 GPa, which raises the
// Rayleigh time step ~7.7x; seed 000 itself used stiffnesses (Kn 6e5 N/m) that are softer still.
dem::Material glass() {
  dem::Material m;
  m.name = "glass";
  m.density_kg_m3 = 2500;
  m.youngs_modulus_Pa = 1e9;
  m.poisson_ratio = 0.25;
  m.restitution = 0.5;
  m.friction = 0.45;
  m.rolling_friction = 0.01;
  return m;
}
dem::Material plexiglas() {
  dem::Material m;
  m.name = "plexiglas";
  m.density_kg_m3 = 1190;
  m.youngs_modulus_Pa = 1e9;
  m.poisson_ratio = 0.35;
  m.restitution = 0.5;
  m.friction = 0.85;
  m.rolling_friction = 0.01;
  return m;
}

dem::Scene lab_mill() {
  dem::Scene s;
  s.materials = {glass(), plexiglas()};
  s.contact = dem::HertzMindlin{};
  geometry::MillGeometry g;
  g.diameter_m = 0.25;
  g.length_m = 0.2;
  g.lifter_rows[0].count = 4;
  g.lifter_rows[0].profile = geometry::Rectangular{0.006, 0.020};
  s.mill = dem::MillWalls{g, 1, 1, 1};
  s.media = {{0.025, 0, 90, 0}, {0.016, 0, 500, 0}};
  s.mill_speed_rad_s = core::rpm_to_rad_s(71);
  return s;
}

dem::Scene big_mill() {
  dem::Scene s;
  s.materials = {glass(), plexiglas()};
  s.contact = dem::HertzMindlin{};
  geometry::MillGeometry g;
  g.diameter_m = 0.5;
  g.length_m = 0.5;
  g.lifter_rows[0].count = 8;
  g.lifter_rows[0].profile = geometry::Rectangular{0.012, 0.030};
  s.mill = dem::MillWalls{g, 1, 1, 1};
  s.media = {{0.016, 0, 10000, 0}};
  s.mill_speed_rad_s = 0.75 * core::rpm_to_rad_s(core::critical_speed_rpm(0.5, 0.016));
  return s;
}

// The materials of configs/tehran_lab_mill.toml (seed 000 Table 4 plus its chosen values).
dem::Material config_material(const char* name, double rho, double kn, double ks, double mu) {
  dem::Material m;
  m.name = name;
  m.density_kg_m3 = rho;
  m.kn_N_m = kn;
  m.ks_N_m = ks;
  m.friction = mu;
  m.restitution = 0.5;
  m.youngs_modulus_Pa = 1e8;
  m.poisson_ratio = std::string(name).rfind("glass", 0) == 0 ? 0.25 : 0.35;
  m.rolling_friction = 0.01;
  return m;
}

// configs/tehran_lab_mill.toml: materials plexiglas (shell), plexiglas_lid, plastic (lifters), glass_big, glass_small.
dem::Scene config_lab_mill(bool hertz, double lifter_height_m) {
  dem::Scene s;
  s.materials = {config_material("plexiglas", 1190, 4e5, 4e5, 0.85), config_material("plexiglas_lid", 1190, 4e5, 4e5, 0.85),
                 config_material("plastic", 1200, 4e5, 4e5, 0.85), config_material("glass_big", 2500, 6e5, 8e6, 0.25),
                 config_material("glass_small", 2500, 6e5, 8e6, 0.45)};
  if (hertz) {
    s.contact = dem::HertzMindlin{};
    s.rolling_friction = true;
  } else {
    s.contact = dem::Linear{};
    s.rolling_friction = false;
  }
  geometry::MillGeometry g;
  g.diameter_m = 0.25;
  g.length_m = 0.2;
  g.lifter_rows[0].count = 4;
  g.lifter_rows[0].profile = geometry::Rectangular{lifter_height_m, 0.020};
  s.mill = dem::MillWalls{g, 0, 2, 1};
  s.media = {{0.025, 3, 90, 0}, {0.016, 4, 500, 0}};
  s.mill_speed_rad_s = core::rpm_to_rad_s(71);
  return s;
}

// LIFTOPT_BENCH_PROFILE=1: each thread's CPU seconds by phase (dem::ThreadProfile), the serial share of the
// step, and the speed-up the measured work allows on this many threads on otherwise idle cores: the serial part
// plus, for each parallel pass, its busiest thread's work (a lower bound of the step's time, as the busiest
// thread of a pass may change from step to step), against the serial part plus all the work on one thread.
void print_profile(const dem::RunRecord& r) {
  const dem::ThreadProfile& p = r.thread_profile;
  const int T = static_cast<int>(p.total_cpu_s.size());
  const double serial = p.serial_step_cpu_s + p.serial_rebuild_cpu_s + p.between_steps_cpu_s;
  double work = 0, fmax = 0, umax = 0, smax = 0;
  for (int t = 0; t < T; ++t) {
    work += p.forces_cpu_s[t] + p.update_cpu_s[t] + p.search_cpu_s[t];
    fmax = std::max(fmax, p.forces_cpu_s[t]), umax = std::max(umax, p.update_cpu_s[t]), smax = std::max(smax, p.search_cpu_s[t]);
  }
  const double us = 1e6 / static_cast<double>(std::max<std::int64_t>(1, p.steps));
  std::printf("     profile, CPU us per step (%lld steps, %lld rebuilds, %.2f team synchronisations per step):\n",
              static_cast<long long>(p.steps), static_cast<long long>(p.rebuilds), p.synchronisations_per_step);
  for (int t = 0; t < T; ++t) {
    const double own = p.forces_cpu_s[t] + p.update_cpu_s[t] + p.search_cpu_s[t] + (t == 0 ? serial : 0);
    std::printf("       thread %d: forces %.1f, update %.1f, pair search %.1f, waiting and other %.1f, total %.1f\n", t,
                p.forces_cpu_s[t] * us, p.update_cpu_s[t] * us, p.search_cpu_s[t] * us, (p.total_cpu_s[t] - own) * us,
                p.total_cpu_s[t] * us);
  }
  std::printf("       serial (thread 0 alone): step %.1f, rebuild %.1f, between steps %.1f: %.1f %% of the serial + parallel work\n",
              p.serial_step_cpu_s * us, p.serial_rebuild_cpu_s * us, p.between_steps_cpu_s * us, 100 * serial / (serial + work));
  const double balance = (fmax + umax + smax) * T / std::max(1e-300, work);
  std::printf("       busiest thread's share of each pass x threads: %.3f (1 = balanced); attainable speed-up on %d threads: "
              "%.2fx (%.2fx if balanced)\n",
              balance, T, (serial + work) / (serial + fmax + umax + smax), (serial + work) / (serial + work / T));
}

void run(const char* name, const dem::Scene& scene, int threads, double spinup, double measured,
         const dem::Settings& base = {}) {
  dem::Settings st = base;
  st.samples_per_revolution = 72;  // the sampling docs/performance.md's figures were measured with
  st.threads = threads;
  st.spinup_revolutions = spinup;
  st.measured_revolutions = measured;
  st.record_collisions = false;
  if (const char* skin = std::getenv("LIFTOPT_BENCH_SKIN")) st.skin_fraction = std::atof(skin);  // tuning aid
  if (const char* near = std::getenv("LIFTOPT_BENCH_NEAR")) st.near_skin_fraction = std::atof(near);  // tuning aid
  if (const char* block = std::getenv("LIFTOPT_BENCH_BLOCK")) st.particles_per_block = std::atoi(block);  // tuning aid
  const char* profile = std::getenv("LIFTOPT_BENCH_PROFILE");
  st.profile_threads = profile && *profile && std::string(profile) != "0";
  if (const char* b = std::getenv("LIFTOPT_BENCH_BALANCE")) st.balance_threads_by_work = std::string(b) != "counts";  // measurement aid
  const std::clock_t c0 = std::clock();
  const dem::RunRecord r = dem::simulate(scene, st, 1);
  const double cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  // the linear model has no Rayleigh time (its step is a fraction of sqrt(m/k))
  char dt_rule[64];
  if (r.rayleigh_time_s > 0) {
    std::snprintf(dt_rule, sizeof dt_rule, "%.0f %% Rayleigh", 100 * r.timestep_s / r.rayleigh_time_s);
  } else {
    std::snprintf(dt_rule, sizeof dt_rule, "linear: sqrt(m/k) rule");
  }
  std::printf(
      "%-4s threads %d: %5d particles, dt %.3g s (%s), %lld steps, settle %.3f s sim, wall %.2f s, "
      "CPU %.2f s\n"
      "     particle-steps/s: %.3g whole run, %.3g measured window, %.3g per CPU second (whole run); rebuilds %lld\n"
      "     net power %.3f +- %.3f W (work %.3f W), KE %.4f J, energy balance error %.2e\n"
      "     memory: %zu B/particle + contacts %zu B (%.0f B/particle)\n",
      name, threads, r.particles, r.timestep_s, dt_rule, static_cast<long long>(r.steps),
      r.settle_time_s, r.wall_seconds, cpu_s, r.particle_steps_per_second, r.measured_particle_steps_per_second,
      static_cast<double>(r.particles) * static_cast<double>(r.steps) / cpu_s, static_cast<long long>(r.neighbour_rebuilds),
      r.net_power_W.mean, r.net_power_W.stderr_, r.net_power_work_W.mean, r.kinetic_energy_J.mean,
      r.energy_balance_error, r.bytes_per_particle, r.contact_bytes,
      static_cast<double>(r.contact_bytes) / r.particles);
  if (st.profile_threads) print_profile(r);
  std::fflush(stdout);
}

}  // namespace

// Net power of the lab mill at the default time step (20 % of the Rayleigh time) against half of it, over
// measured_revs revolutions (3 by default; the batch-means standard error of 3 revolutions understates how far
// two realisations of the chaotic charge can differ, so give more for a firm figure).
void timestep_check(double measured_revs) {
  const dem::Scene scene = lab_mill();
  double p[2], e[2];
  for (int k = 0; k < 2; ++k) {
    dem::Settings st;
    st.timestep_fraction = k == 0 ? 0.2 : 0.1;
    st.measured_revolutions = measured_revs;
    st.record_collisions = false;
    const dem::RunRecord r = dem::simulate(scene, st, 1);
    p[k] = r.net_power_W.mean;
    e[k] = r.net_power_W.stderr_;
    std::printf("timestep %.0f %% Rayleigh (%.3g s): net power %.3f +- %.3f W, KE %.4f J, wall %.1f s\n",
                100 * st.timestep_fraction, r.timestep_s, p[k], e[k], r.kinetic_energy_J.mean, r.wall_seconds);
    std::fflush(stdout);
  }
  std::printf("net power change from halving the time step: %.2f %% (combined standard error %.2f %%)\n",
              100 * (p[0] - p[1]) / p[1], 100 * std::hypot(e[0], e[1]) / p[1]);
}

// The centrifuging ring of tests/objectives/trend_test.cpp (150 mm mill, 8 lifters, 200 balls, 150 % of critical):
// its residual net power, for checking kernel changes against that test's 3 % limit.
void ring_check(int threads) {
  dem::Material gl = glass();
  gl.youngs_modulus_Pa = 1e8;
  gl.friction = 0.5;
  dem::Material g2 = gl;
  g2.friction = 0.7;
  dem::Scene s;
  s.materials = {gl, g2};
  s.contact = dem::HertzMindlin{};
  geometry::MillGeometry m;
  m.diameter_m = 0.15;
  m.length_m = 0.05;
  m.lifter_rows[0].count = 8;
  m.lifter_rows[0].profile = geometry::Rectangular{0.008, 0.010};
  s.mill = dem::MillWalls{m, 1, 1, 1};
  s.media = {{0.010, 0, 200, 0}};
  s.mill_speed_rad_s = core::rpm_to_rad_s(1.5 * core::critical_speed_rpm(0.15, 0.010));
  dem::Settings st;
  st.spinup_revolutions = 8;
  st.measured_revolutions = 2;
  st.snapshot_every_samples = 1;
  st.threads = threads;
  if (const char* v = std::getenv("LIFTOPT_BENCH_REORDER")) st.reorder_every_rebuilds = std::atoi(v);  // tuning aid
  const int seed = std::getenv("LIFTOPT_BENCH_SEED") ? std::atoi(std::getenv("LIFTOPT_BENCH_SEED")) : 7;
  const dem::RunRecord r = dem::simulate(s, st, static_cast<std::uint64_t>(seed));
  std::printf("ring threads %d: net power %.4f +- %.4f W, M g R omega %.4f W, %.2f %%, wall %.1f s\n", threads,
              r.net_power_W.mean, r.net_power_W.stderr_, r.charge_mass_kg * 9.81 * 0.075 * r.mill_speed_rad_s,
              100 * r.net_power_W.mean / (r.charge_mass_kg * 9.81 * 0.075 * r.mill_speed_rad_s), r.wall_seconds);
}

// The shipped industrial config, read as `liftopt evaluate` reads it (its own time step, settling and contact
// settings), with the slice `thickness_factor` times as thick (the charge scales with it: fill fractions and
// masses are per mill volume).
study::MillCase industrial_case(double thickness_factor, double ball_filling = 0) {
  std::vector<std::string> overrides;
  if (thickness_factor != 1) {
    const study::MillSpec base = app::load_config(LIFTOPT_SOURCE_DIR "/configs/industrial_ball_mill.toml");
    overrides.push_back("mill.length_m=" + std::to_string(base.mill.length_m * thickness_factor));
  }
  if (ball_filling > 0) overrides.push_back("media.balls.ball_filling_fraction=" + std::to_string(ball_filling));
  return study::build_mill_case(app::load_config(LIFTOPT_SOURCE_DIR "/configs/industrial_ball_mill.toml", overrides));
}

int main(int argc, char** argv) {
  const std::string which = argc > 1 ? argv[1] : "all";
  if (which == "industrial") {
    const study::MillCase c = industrial_case(1);
    const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
    const double revs = argc > 3 ? std::atof(argv[3]) : c.settings.measured_revolutions;
    const double spinup = argc > 4 ? std::atof(argv[4]) : c.settings.spinup_revolutions;
    run("ind", c.scene, threads, spinup, revs, c.settings);
    return 0;
  }
  if (which == "scale") {
    const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
    // about 10^3, 10^4 and 10^5 balls: a periodic slice must be at least twice the interaction range (0.6 x the
    // config's 0.32 m is the thinnest), so the 10^3 case is that slice with a 4 % ball filling instead of 32 %
    const struct { const char* name; double thickness, filling; } cases[] = {{"1e3", 0.6, 0.04}, {"1e4", 1, 0}, {"1e5", 8, 0}};
    for (const auto& k : cases) {
      study::MillCase c = industrial_case(k.thickness, k.filling);
      // a cost measurement, not a figure: settle only the minimum time (the charge still moving when the mill
      // starts changes the rate little), so the 10^5-particle case takes minutes, not tens of them
      c.settings.settle_kinetic_energy_per_particle_J = 1e300;
      run(k.name, c.scene, threads, 0.05, 0.05, c.settings);
    }
    return 0;
  }
  if (which == "ring") {
    ring_check(argc > 2 ? std::atoi(argv[2]) : 1);
    return 0;
  }
  if (which == "dtcheck") {
    timestep_check(argc > 2 ? std::atof(argv[2]) : 3);
    return 0;
  }
  const int only_threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const double big_revs = argc > 3 ? std::atof(argv[3]) : 0.25;  // measured revolutions of the big mill
  for (int t : {1, 2}) {
    if (only_threads && t != only_threads) continue;
    if (which == "all" || which == "lab") run("lab", lab_mill(), t, 1, 3);
    if (which == "all" || which == "big") run("big", big_mill(), t, 0.1, big_revs);
    if (which == "all" || which == "cross") run("cross", config_lab_mill(true, 0.004), t, 1, 3);
    if (which == "cross6") run("cross6", config_lab_mill(true, 0.006), t, 1, 3);
    if (which == "all" || which == "linear") run("linear", config_lab_mill(false, 0.006), t, 1, 3);
  }
  return 0;
}
