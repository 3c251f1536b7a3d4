#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "dem/run_record.hpp"
#include "dem/scene.hpp"
#include "dem/settings.hpp"

/// The DEM kernel's entry points: plain structs in, RunRecord out.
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

/// Runs scene with settings: fills Scene::media into the mill, settles, spins up and measures.
/// Throws core::InputError for an invalid scene or settings, core::RunError when the run goes wrong
/// (NaN, overlap beyond Settings::overlap_limit_fraction, a particle leaving the mill, settling that never ends).
RunRecord simulate(const Scene& scene, const Settings& settings, std::uint64_t seed, const Progress* progress = nullptr);

/// The particles Scene::media describes, placed without overlap (random sequential placement, seeded) in the
/// lower part of the mill clear of shell, lifters and lids (mill frame at angle 0 = lab frame at t = 0).
std::vector<Particle> fill_media(const Scene& scene, std::uint64_t seed);

/// The time step simulate() would use for this scene (after filling) and settings.
double automatic_timestep_s(const Scene& scene, const Settings& settings);

}  // namespace liftopt::dem
