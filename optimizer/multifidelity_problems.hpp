#pragma once
#include <string>
#include <vector>

/// Multi-fidelity test problems with published formulas, to judge multi-fidelity surrogates and searches. Inputs
/// are in [0, 1]^d; levels run cheapest first (level 0 the cheapest, the last the full fidelity); every objective
/// is minimised. Knows nothing of mills.
namespace liftopt::optimizer {

struct MultiFidelityProblem {
  std::string name;
  int variables = 1;
  int objectives = 1;
  /// Cost of one evaluation at each level (arbitrary units; the ratios matter).
  std::vector<double> costs;
  /// Single-objective problems: the minimum of the full-fidelity objective and where it is (empty when not known).
  double optimum = 0;
  std::vector<double> optimum_x;
  /// Multi-objective problems: reference point and the hypervolume of the true full-fidelity front.
  std::vector<double> reference_point;
  double true_hypervolume = 0;
  /// Where the formulas come from.
  std::string source;

  int levels() const { return static_cast<int>(costs.size()); }
  /// The objectives at x and `level` (0 .. levels()-1). x outside [0, 1]^d or a level out of range is a
  /// programmer's error (std::invalid_argument).
  std::vector<double> evaluate(const std::vector<double>& x, int level) const;
};

/// "forrester", "currin", "park", "zdt1_mf" or "dtlz2_mf"; throws core::InputError naming the known problems otherwise.
MultiFidelityProblem multifidelity_problem(const std::string& name);

/// Names of the built-in multi-fidelity problems.
std::vector<std::string> multifidelity_problem_names();

/// The individual formulas (inputs as in the sources; see the .cpp for each citation).
double forrester_high(double x);
double forrester_low(double x);
double currin_high(double x1, double x2);
double currin_low(double x1, double x2);
double park_high(const std::vector<double>& x);
double park_low(const std::vector<double>& x);

}  // namespace liftopt::optimizer
