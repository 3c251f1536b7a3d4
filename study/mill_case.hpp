#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "study/spec.hpp"
#include "dem/scene.hpp"
#include "dem/settings.hpp"

/// Turns a checked MillSpec into what the DEM kernel runs.
namespace liftopt::study {

/// A DEM scene, its settings and seed, built from a config.
struct MillCase {
  dem::Scene scene;
  dem::Settings settings;
  std::uint64_t seed = 1;
};

/// Builds the scene (materials, media classes, mill walls, speed, contact model) and the run settings.
MillCase build_mill_case(const MillSpec& config);

/// The DEM threads each of `jobs` simultaneous runs gets when its config says run.threads = 0: 0 (the engine
/// chooses, dem::Settings::threads) for a single job, else the cores shared out, at least one each, so that
/// parallel runs never ask for more threads than there are cores.
int threads_per_job(int jobs);

}  // namespace liftopt::study
