// Reproducibility, thread independence, and the errors a run that goes wrong must raise.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>
#include <cmath>
#include <omp.h>
#include <string>
#include <utility>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/wall_query.hpp"
#include "dem_test_util.hpp"

namespace liftopt::dem {
namespace {
using testing::glass;

Settings short_run(int threads) {
  Settings st;
  st.threads = threads;
  st.spinup_revolutions = 0.05;
  st.measured_revolutions = 0.1;
  st.reorder_every_rebuilds = 3;  // exercise the reordering and the history transfer often
  return st;
}

// Two runs that must be the same run: every final position and spin, the power and the step count, bit for bit.
void expect_identical(const RunRecord& a, const RunRecord& b) {
  ASSERT_EQ(a.final_particles.size(), b.final_particles.size());
  for (std::size_t i = 0; i < a.final_particles.size(); ++i) {
    EXPECT_EQ(a.final_particles[i].position_m, b.final_particles[i].position_m) << i;
    EXPECT_EQ(a.final_particles[i].angular_velocity_rad_s, b.final_particles[i].angular_velocity_rad_s) << i;
  }
  EXPECT_EQ(a.net_power_W.mean, b.net_power_W.mean);
  EXPECT_EQ(a.steps, b.steps);
}

// Same scene, settings and seed on one thread: bit-identical results (nothing depends on addresses, clocks or
// unordered containers). A different seed fills the mill differently.
TEST(Run, SameSeedGivesIdenticalResultsOnOneThread) {
  const Scene s = testing::small_mill(60, 4, 0.75);
  const RunRecord a = simulate(s, short_run(1), 11), b = simulate(s, short_run(1), 11), c = simulate(s, short_run(1), 12);
  expect_identical(a, b);
  EXPECT_NE(a.final_particles[0].position_m, c.final_particles[0].position_m);
}

// The near list only narrows which listed pairs the per-step screen looks at: no pair outside it can touch
// before it is rebuilt, so any near_skin_fraction gives the very same run, bit for bit. 0.05 rebuilds it every
// few steps, 1 hardly ever; a bug in the displacement test or in the rebuild would let a contact be missed.
TEST(Run, NearListWidthDoesNotChangeTheResult) {
  const Scene s = testing::small_mill(60, 4, 0.75);
  Settings narrow = short_run(1), wide = short_run(1);
  narrow.near_skin_fraction = 0.05;
  wide.near_skin_fraction = 1;
  const RunRecord a = simulate(s, narrow, 11), b = simulate(s, wide, 11);
  expect_identical(a, b);
  EXPECT_EQ(a.collisions_begun, b.collisions_begun);
}

void expect_same_double(double a, double b, const std::string& what) {
  // bit for bit, NaN included (a standard error of a single batch is NaN in both runs)
  EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << what << ": " << a << " vs " << b;
}

void expect_same_estimate(const Estimate& a, const Estimate& b, const std::string& what) {
  expect_same_double(a.mean, b.mean, what + " mean");
  expect_same_double(a.stderr_, b.stderr_, what + " stderr");
}

// Every figure of two runs that must be the same run, bit for bit: powers, energies, the energy books, wall
// torques and work, lifter loads, the collision log in its order, the time series, the final state.
void expect_same_record(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.neighbour_rebuilds, b.neighbour_rebuilds);
  expect_same_estimate(a.net_power_W, b.net_power_W, "net power");
  expect_same_estimate(a.net_power_work_W, b.net_power_work_W, "net power from work");
  expect_same_estimate(a.torque_N_m, b.torque_N_m, "torque");
  for (int w = 0; w < wall_kind_count; ++w) expect_same_estimate(a.torque_by_wall_N_m[w], b.torque_by_wall_N_m[w], "wall torque " + std::to_string(w));
  expect_same_estimate(a.kinetic_energy_J, b.kinetic_energy_J, "KE");
  expect_same_estimate(a.rotational_energy_J, b.rotational_energy_J, "rotational KE");
  expect_same_estimate(a.dissipation_W, b.dissipation_W, "dissipation");
  expect_same_estimate(a.contacts_ball_ball, b.contacts_ball_ball, "ball-ball contacts");
  expect_same_estimate(a.contacts_ball_wall, b.contacts_ball_wall, "ball-wall contacts");
  expect_same_estimate(a.x_cm_m, b.x_cm_m, "x_cm");
  for (int m = 0; m < mechanism_count; ++m)
    for (int k = 0; k < pair_kind_count; ++k)
      expect_same_double(a.dissipated_J[m][k], b.dissipated_J[m][k], "dissipated " + std::to_string(m) + " " + std::to_string(k));
  expect_same_double(a.wall_work_J, b.wall_work_J, "wall work");
  expect_same_double(a.delta_mechanical_energy_J, b.delta_mechanical_energy_J, "delta mechanical energy");
  EXPECT_EQ(a.collisions_begun, b.collisions_begun);
  ASSERT_EQ(a.lifter_loads.size(), b.lifter_loads.size());
  for (std::size_t l = 0; l < a.lifter_loads.size(); ++l) {
    expect_same_double(a.lifter_loads[l].mean_force_N, b.lifter_loads[l].mean_force_N, "lifter mean force");
    expect_same_double(a.lifter_loads[l].peak_force_N, b.lifter_loads[l].peak_force_N, "lifter peak force");
    expect_same_double(a.lifter_loads[l].impact_energy_J, b.lifter_loads[l].impact_energy_J, "lifter impact energy");
  }
  ASSERT_EQ(a.collisions.size(), b.collisions.size());
  for (std::size_t c = 0; c < a.collisions.size(); ++c) {
    EXPECT_EQ(a.collisions[c].particle, b.collisions[c].particle) << c;
    EXPECT_EQ(a.collisions[c].other, b.collisions[c].other) << c;
    EXPECT_EQ(a.collisions[c].dissipated_J, b.collisions[c].dissipated_J) << c;
  }
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t q = 0; q < a.samples.size(); ++q) {
    expect_same_double(a.samples[q].kinetic_energy_J, b.samples[q].kinetic_energy_J, "sample KE");
    expect_same_double(a.samples[q].torque_N_m, b.samples[q].torque_N_m, "sample torque");
  }
  ASSERT_EQ(a.final_particles.size(), b.final_particles.size());
  for (std::size_t i = 0; i < a.final_particles.size(); ++i) {
    EXPECT_EQ(a.final_particles[i].position_m, b.final_particles[i].position_m) << i;
    EXPECT_EQ(a.final_particles[i].velocity_m_s, b.final_particles[i].velocity_m_s) << i;
    EXPECT_EQ(a.final_particles[i].angular_velocity_rad_s, b.final_particles[i].angular_velocity_rad_s) << i;
  }
}

// The run of `s` on 1 thread (a window with steps and ball-ball contacts in it), and the same record on 2 and 3.
RunRecord expect_same_on_2_and_3_threads(const Scene& s, Settings st) {
  st.threads = 1;
  const RunRecord one = simulate(s, st, 5);
  EXPECT_GT(one.measured_steps, 300);
  EXPECT_GT(one.contacts_ball_ball.mean, 30);
  for (int threads : {2, 3}) {
    SCOPED_TRACE(threads);
    st.threads = threads;
    const RunRecord r = simulate(s, st, 5);
    EXPECT_EQ(r.threads, threads);
    expect_same_record(one, r);
  }
  return one;
}

// The thread count changes nothing: the force, torque and energy sums run over fixed blocks of particles in a
// fixed order, whichever thread computes a block. A small mill with lifters (so pairs, shell, lifter and lid
// contacts all count) from the fill through settling, spin-up and a short window, on 1, 2 and 3 threads; 20
// particles per block makes 7 blocks, so pairs reach across blocks and threads own uneven block counts; a
// one-block charge asked for 3 threads runs on 1 (a thread takes whole blocks, so the others would only wait).
TEST(Run, ThreadCountChangesNoFigure) {
  const Scene s = testing::small_mill(150, 4, 0.75);
  Settings st = short_run(1);
  st.spinup_revolutions = 0.02;
  st.measured_revolutions = 0.05;
  st.particles_per_block = 20;
  const RunRecord one = expect_same_on_2_and_3_threads(s, st);
  ASSERT_GT(one.collisions.size(), 10u);
  ASSERT_GT(std::abs(one.torque_by_wall_N_m[1].mean), 0);  // the lifters carry load
  st.particles_per_block = 1000;
  st.threads = 1;
  const RunRecord single = simulate(s, st, 5);
  st.threads = 3;
  const RunRecord clamped = simulate(s, st, 5);
  EXPECT_EQ(clamped.threads, 1);
  expect_same_record(single, clamped);
}

// A periodic slice (no lids; 10 mm balls in 50 mm make 4 layers of cells along z) on 1, 2 and 3 threads: the same
// figures. Its pair search's work per particle differs by layer (the first also searches the last one's rows
// through the wrap), so the threads' shares of the search follow that work rather than the particle count, and
// the sorting and unsorted rebuilds (every third one sorts) both run on several threads.
TEST(Run, ThreadCountChangesNoFigureOnAPeriodicSlice) {
  Scene s = testing::small_mill(150, 4, 0.75);
  s.mill->geometry.periodic_axial = true;
  Settings st = short_run(1);
  st.spinup_revolutions = 0.02;
  st.measured_revolutions = 0.05;
  st.particles_per_block = 20;
  expect_same_on_2_and_3_threads(s, st);
}

// The thread profile (Settings::profile_threads) changes no figure, and it accounts for each thread: every
// step and rebuild counted, every thread with force and update work, thread 0's serial parts, each thread's
// total at least its own work, and per step the three synchronisations of the step's region (its start, the
// barrier between the force and update passes, its end) plus those of the rebuilds (4 of the pair search's
// region and up to 36 in all).
TEST(Run, ThreadProfileAccountsForEachThread) {
  const Scene s = testing::small_mill(150, 4, 0.75);
  Settings st = short_run(2);
  st.spinup_revolutions = 0.02;
  st.measured_revolutions = 0.03;
  st.particles_per_block = 20;
  const RunRecord plain = simulate(s, st, 5);
  st.profile_threads = true;
  const RunRecord r = simulate(s, st, 5);
  expect_same_record(plain, r);
  EXPECT_TRUE(plain.thread_profile.total_cpu_s.empty());
  const ThreadProfile& p = r.thread_profile;
  ASSERT_EQ(r.threads, 2);
  EXPECT_EQ(p.steps, r.steps);
  EXPECT_EQ(p.rebuilds, r.neighbour_rebuilds);
  ASSERT_EQ(p.total_cpu_s.size(), 2u);
  ASSERT_EQ(p.forces_cpu_s.size(), 2u);
  for (int t = 0; t < 2; ++t) {
    SCOPED_TRACE(t);
    EXPECT_GT(p.forces_cpu_s[t], 0);
    EXPECT_GT(p.update_cpu_s[t], 0);
    EXPECT_GT(p.search_cpu_s[t], 0);
    EXPECT_GE(p.total_cpu_s[t], p.forces_cpu_s[t] + p.update_cpu_s[t] + p.search_cpu_s[t]);
  }
  EXPECT_GT(p.serial_step_cpu_s, 0);
  EXPECT_GT(p.serial_rebuild_cpu_s, 0);
  const double per_rebuild = static_cast<double>(p.rebuilds) / static_cast<double>(p.steps);
  EXPECT_GE(p.synchronisations_per_step, 3.0 + 4.0 * per_rebuild);
  EXPECT_LE(p.synchronisations_per_step, 3.0 + 40.0 * per_rebuild);
}

// threads = 0 lets the engine choose from the filled particle count: one thread for a small charge (where a
// second thread's barriers cost what it saves), every OpenMP thread once the charge reaches the threshold.
TEST(Run, AutomaticThreadCountFollowsTheParticleCount) {
  const Scene s = testing::small_mill(60, 4, 0.75);
  Settings st = short_run(0);
  st.spinup_revolutions = 0;
  st.measured_revolutions = 0.001;
  EXPECT_EQ(simulate(s, st, 3).threads, 1);
  st.auto_threads_min_particles = 60;
  st.particles_per_block = 20;  // 3 blocks: a thread takes whole blocks, so at most 3 threads
  EXPECT_EQ(simulate(s, st, 3).threads, std::min(3, std::max(1, omp_get_max_threads())));
  st.threads = -1;
  EXPECT_THROW(simulate(s, st, 3), core::InputError);
}

void expect_run_error(const Scene& s, const Settings& st, const std::string& cause) {
  try {
    simulate(s, st, 1);
    ADD_FAILURE() << "expected a RunError about " << cause;
  } catch (const core::RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(cause), std::string::npos) << m;
    EXPECT_NE(m.find("step"), std::string::npos) << m;
    EXPECT_NE(m.find("Likely fix"), std::string::npos) << m;
  }
}

// Two spheres placed overlapping by half a radius: beyond overlap_limit_fraction = 0.25 at the first step.
TEST(Run, ExcessiveOverlapIsARunError) {
  Scene s;
  s.materials = {glass()};
  s.particles.push_back(Particle{0.01, 0, core::Vec3(0, 0, 0), core::Vec3::Zero(), core::Vec3::Zero()});
  s.particles.push_back(Particle{0.01, 0, core::Vec3(0.015, 0, 0), core::Vec3::Zero(), core::Vec3::Zero()});
  expect_run_error(s, testing::rest_settings(1e-3), "overlap");
}

// A velocity of 1e200 m/s is finite input, but its kinetic energy overflows to infinity: non-finite state.
TEST(Run, NonFiniteStateIsARunError) {
  Scene s;
  s.materials = {glass()};
  s.particles.push_back(Particle{0.01, 0, core::Vec3(0, 0, 0), core::Vec3(1e200, 0, 0), core::Vec3::Zero()});
  expect_run_error(s, testing::rest_settings(1e-3, 1e-5), "non-finite");
}

// A ball shot outward at 1e4 m/s crosses the shell within one step of 1e-5 s (10 cm): it leaves the mill.
// The overlap limit is raised so that the escape, not the overlap, is what is caught.
TEST(Run, ParticleLeavingTheMillIsARunError) {
  Scene s = testing::small_mill(0, 0, 0.0);
  s.particles.push_back(Particle{0.005, 0, core::Vec3(0, -0.06, 0.025), core::Vec3(0, -1e4, 0), core::Vec3::Zero()});
  Settings st = testing::rest_settings(1e-3, 1e-5);
  st.overlap_limit_fraction = 0.99;
  expect_run_error(s, st, "left the mill through the shell");
  Scene lid = testing::small_mill(0, 0, 0.0);
  lid.particles.push_back(Particle{0.005, 0, core::Vec3(0, -0.06, 0.025), core::Vec3(0, 0, 1e4), core::Vec3::Zero()});
  expect_run_error(lid, st, "past a lid");
}

// Perfectly elastic balls (e = 1, no friction) never settle: the settling cap raises a clear error.
TEST(Run, SettlingThatNeverEndsIsARunError) {
  Scene s = testing::small_mill(30, 0, 0.5);
  s.materials[0].restitution = 1.0;
  s.materials[0].friction = 0;
  s.materials[1].restitution = 1.0;
  s.materials[1].friction = 0;
  Settings st;
  st.settle_max_s = 0.2;
  expect_run_error(s, st, "did not settle");
}

// Batch means over whole revolutions only: a batch of part of a revolution sees the lifters in other positions
// than the others. 2.5 measured revolutions give 2 batches of one revolution (the half is in the window totals
// only), 3 give 3, and under one revolution the window is one batch. The empty mill makes the runs instant.
TEST(Run, BatchesAreWholeRevolutions) {
  const Scene s = testing::small_mill(0, 4, 0.75);
  Settings st;
  st.spinup_revolutions = 0;
  for (const auto& [revs, batches] : {std::pair{2.5, 2}, std::pair{3.0, 3}, std::pair{0.4, 1}}) {
    st.measured_revolutions = revs;
    EXPECT_EQ(simulate(s, st, 1).net_power_W.batches, batches) << revs << " revolutions";
  }
}

// Invalid input is an InputError listing every problem, not a RunError.
TEST(Run, InvalidSceneIsAnInputError) {
  Scene s;
  s.materials = {glass()};
  s.materials[0].restitution = 0;
  s.particles.push_back(Particle{-1, 3, core::Vec3::Zero(), core::Vec3::Zero(), core::Vec3::Zero()});
  try {
    simulate(s, testing::rest_settings(1e-3), 1);
    ADD_FAILURE() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.problems().size(), 3u) << e.what();
  }
}

}  // namespace
}  // namespace liftopt::dem

namespace liftopt::dem {
namespace {
// Filling by fill fraction: 15 % of the mill volume pi R^2 L = 8.84e-4 m3 as solid 10 mm balls (5.24e-7 m3 each)
// is round(253.1) = 253 balls, placed without overlap, clear of shell, lifters and lids (every wall gap > r).
TEST(Fill, FillFractionPlacesTheRightCountWithoutOverlap) {
  Scene s = testing::small_mill(0, 4, 0.75);
  s.media = {{0.010, 0, 0, 0.15}};
  const std::vector<Particle> p = fill_media(s, 3);
  ASSERT_EQ(p.size(), 253u);
  const geometry::WallQuery wq(s.mill->geometry);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GT(wq.nearest(p[i].position_m).gap_m, p[i].radius_m) << i;
    for (std::size_t j = i + 1; j < p.size(); ++j)
      EXPECT_GE((p[i].position_m - p[j].position_m).norm(), p[i].radius_m + p[j].radius_m) << i << " " << j;
  }
}
}  // namespace
}  // namespace liftopt::dem

namespace liftopt::dem {
namespace {
// The fill is a packed bed, not a cloud: 253 balls of 10 mm (15 % of the 150 x 50 mm mill) deposited bottom up
// fill the part of the mill below their top (the 95th percentile of the ball tops) at a solid fraction of at least
// 0.35. The random placement in the air this replaced spread them over a taller region at a lower solid fraction
// (not measured here), so the charge fell and bounced for most of the settling.
TEST(Fill, MediaAreDepositedAsAPackedBed) {
  Scene s = testing::small_mill(0, 4, 0.75);
  s.media = {{0.010, 0, 0, 0.15}};
  const std::vector<Particle> p = fill_media(s, 3);
  ASSERT_EQ(p.size(), 253u);
  std::vector<double> tops;
  for (const Particle& q : p) tops.push_back(q.position_m.y() + q.radius_m);
  std::sort(tops.begin(), tops.end());
  const double h = tops[tops.size() * 95 / 100], R = 0.075, L = 0.05;
  const double segment = R * R * std::acos(-h / R) + h * std::sqrt(R * R - h * h);  // disc area below y = h
  double solid = 0;
  for (const Particle& q : p)
    if (q.position_m.y() + q.radius_m <= h) solid += 4.0 / 3.0 * core::pi * std::pow(q.radius_m, 3);
  EXPECT_GT(solid / (segment * L), 0.35) << "bed top " << h << " m";
}

// The settled test is relative to m g r: a charge 8 times as dense on springs 8 times as stiff (linear model, so
// every force and mass scales by exactly 8 and the trajectory is the same to the last bit) settles at the same
// step. An absolute threshold in joules settled the heavy charge later; it held a 5 m mill's steel balls to a
// speed several times lower than a lab mill's glass balls.
TEST(Run, SettledTestIsRelativeToTheBallsWeight) {
  auto settle_time = [](double scale, const Settings& st) {
    Scene s = testing::small_mill(60, 4, 0.75);
    s.contact = Linear{};
    for (Material& m : s.materials) m.density_kg_m3 *= scale, m.kn_N_m = 2e4 * scale, m.ks_N_m = 1e4 * scale;
    return simulate(s, st, 5).settle_time_s;
  };
  Settings st = testing::rest_settings(1e-4);
  st.record_collisions = false;
  const double light = settle_time(1, st), heavy = settle_time(8, st);
  EXPECT_GT(light, 0);
  EXPECT_EQ(light, heavy);
  // an absolute threshold (the old rule) between the two charges' relative ones tells them apart
  Settings absolute = st;
  absolute.settle_kinetic_energy_fraction = 0;
  absolute.settle_kinetic_energy_per_particle_J = 2e-6;
  EXPECT_LT(settle_time(1, absolute), settle_time(8, absolute));
}
}  // namespace
}  // namespace liftopt::dem
