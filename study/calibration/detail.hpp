#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer/archive.hpp"
#include "optimizer/design_space.hpp"
#include "optimizer/gaussian_process.hpp"
#include "study/calibration.hpp"

/// What the calibration pieces (study/calibration/*.cpp) share with each other; not part of the study interface.
namespace liftopt::study::calibration_detail {

namespace opt = liftopt::optimizer;

// measured_data.cpp
std::string trim(const std::string& s);
/// A whole field as a finite number; false otherwise.
bool parse_double(const std::string& s, double& v);

// parameters.cpp
std::vector<double> coordinates_of(const std::vector<FitParameter>& ps, const std::vector<double>& values);
std::vector<double> values_of(const std::vector<FitParameter>& ps, const std::vector<double>& coordinates);

// predict.cpp: a prediction as stored in an evaluation's extra JSON, and read back.
nlohmann::json prediction_json(const SetupPrediction& p);
SetupPrediction prediction_from_json(const std::string& text);

// emulators.cpp
/// One GP per setup on its simulated net power over the (unit-scaled) parameter space. Emulating the powers, which
/// vary smoothly and nearly linearly with a material parameter, and not the loss, whose square makes a narrow
/// valley a GP of a few points misplaces, is the usual way of calibrating expensive simulators (Kennedy &
/// O'Hagan 2001).
struct PowerEmulators {
  std::vector<std::vector<double>> unit;     ///< the simulated parameter sets, scaled to [0, 1]
  std::vector<SetupPrediction> simulated;    ///< what the DEM gave there
  std::vector<opt::GaussianProcess> gp;      ///< per setup
  const CalibrationProblem* problem = nullptr;

  /// The loss of the emulators' posterior-mean powers at unit point u.
  double loss(const std::vector<double>& u) const {
    const Eigen::Map<const Eigen::VectorXd> q(u.data(), static_cast<Eigen::Index>(u.size()));
    double l = 0;
    for (std::size_t s = 0; s < gp.size(); ++s) {
      const double m = problem->setups[s].measured_W;
      const double r = (gp[s].predict(q).mean - m) / m;
      l += r * r / static_cast<double>(gp.size());
    }
    return l;
  }
};

std::vector<double> to_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& coords);
std::vector<double> from_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& u);
/// The emulators of every ok, finite record; throws core::RunError with fewer than 2.
PowerEmulators fit_emulators(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                             const std::vector<opt::EvaluationRecord>& records, std::uint64_t seed);
/// The loss minimum of the emulated powers, minimised with NLopt from the best evaluated points and the centre.
std::vector<double> emulated_optimum(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                                     const std::vector<opt::EvaluationRecord>& stored, std::uint64_t seed);

}  // namespace liftopt::study::calibration_detail
