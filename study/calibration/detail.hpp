#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

}  // namespace liftopt::study::calibration_detail
