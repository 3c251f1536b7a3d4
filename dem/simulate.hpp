#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "dem/run_record.hpp"
#include "dem/scene.hpp"
#include "dem/settings.hpp"

/// The DEM kernel's entry points: plain structs in, RunRecord out.
///
/// Typical use (a mill evaluation):
///
///     dem::Scene scene;
///     scene.materials = {glass, plexiglas};                  // dem::Material, indices used below
///     scene.contact = dem::HertzMindlin{};                    // or dem::Linear{}
///     scene.mill = dem::MillWalls{mill_geometry, 1, 1, 1};    // shell, lifter, lid materials
///     scene.media = {{0.025, 0, 90, 0}, {0.016, 0, 500, 0}};  // diameter, material, count (or fill fraction)
///     scene.mill_speed_rad_s = core::rpm_to_rad_s(71);
///     dem::Settings settings;                                 // 1 spin-up + 3 measured revolutions, dt 20 % Rayleigh
///     const dem::RunRecord run = dem::simulate(scene, settings, seed);
///     run.net_power_W.mean, run.net_power_W.stderr_, run.kinetic_energy_J, run.samples, run.collisions ...
///
/// Everything is in the lab frame of core/frame.hpp; the mill frame (where the geometry lives) is the lab frame
/// rotated by omega t, t counted from the end of settling (the mill is at rest while the charge settles).
/// Energies/forces in the record come from the measured window only. Threads: Settings::threads (OpenMP); the
/// result is the same bit for bit on any thread count (Settings::particles_per_block sets the order of the sums).
namespace liftopt::dem {

/// Progress of a run, for terminals.
struct ProgressInfo {
  std::string phase;           ///< "settle", "spinup", "measure"
  double phase_done = 0;       ///< revolutions (or seconds at rest) done in this phase
  double phase_total = 0;
  std::int64_t steps = 0;
  double steps_per_second = 0;
  double wall_seconds = 0;
  double eta_seconds = 0;      ///< for the rest of the run (spin-up + window)
};

/// A progress callback, called from the calling thread about every interval_s of wall time.
struct Progress {
  std::function<void(const ProgressInfo&)> callback;
  double interval_s = 1.0;
};

/// The stop test of an adaptive run: called at the end of every whole revolution of the measured window with the
/// record so far (its estimates, samples, snapshots and collisions over the revolutions measured, batched as
/// RunRecord::batches_per_revolution says); true ends the window there. The kernel knows no objectives: the
/// caller decides what precision is enough. It is called from the thread that called simulate().
using StopTest = std::function<bool(const RunRecord& so_far)>;

/// Runs scene with settings: fills Scene::media into the mill, settles, spins up and measures.
/// With a `stop` test (a rotating mill only) the run is adaptive: the spin-up runs whole revolutions until the
/// steady-state test of Settings::spinup_change_tolerance passes (at least one, at most
/// ceil(spinup_revolutions)), and the window whole revolutions until `stop` says so or floor(measured_revolutions)
/// are measured (RunRecord::stop_reason says which), its standard errors from Settings::batches_per_revolution
/// batches a revolution (dem/estimate.hpp window_estimate).
/// Throws core::InputError for an invalid scene or settings, core::RunError when the run goes wrong
/// (NaN, overlap beyond Settings::overlap_limit_fraction, a particle leaving the mill, settling that never ends).
RunRecord simulate(const Scene& scene, const Settings& settings, std::uint64_t seed, const Progress* progress = nullptr,
                   const StopTest* stop = nullptr);

/// The particles Scene::media describes, deposited without overlap as a packed bed (each ball at the lowest of
/// many seeded random spots where it rests on the shell or the balls below; dem/fill.cpp) in the lower part of
/// the mill clear of shell, lifters and lids (mill frame at angle 0 = lab frame at t = 0).
std::vector<Particle> fill_media(const Scene& scene, std::uint64_t seed);

/// The time step simulate() would use for this scene (after filling) and settings.
double automatic_timestep_s(const Scene& scene, const Settings& settings);

}  // namespace liftopt::dem
