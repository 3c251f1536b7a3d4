#include "optimizer/multifidelity_problems.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/error.hpp"

namespace liftopt::optimizer {

// Forrester, Sobester & Keane (2007), "Multi-fidelity optimization via surrogate modelling", Proc. R. Soc. A 463,
// 3251-3269, and Forrester, Sobester & Keane (2008), "Engineering design via surrogate modelling", Wiley, sec. 8.5:
// f_e(x) = (6x - 2)^2 sin(12x - 4) on [0, 1]; cheap f_c(x) = A f_e(x) + B (x - 0.5) - C with A = 0.5, B = 10,
// C = -5 (so "+ 5"; the same in the SFU library's forretal08lc and in Emukit's forrester.py). Minimum of f_e
// -6.02074 at x = 0.757249.
double forrester_high(double x) {
  const double a = 6.0 * x - 2.0;
  return a * a * std::sin(12.0 * x - 4.0);
}
double forrester_low(double x) { return 0.5 * forrester_high(x) + 10.0 * (x - 0.5) + 5.0; }

// Currin, Mitchell, Morris & Ylvisaker (1991), "Bayesian prediction of deterministic functions, with applications
// to the design and analysis of computer experiments", JASA 86, 953-963 (the "exponential" function):
// f(x) = [1 - exp(-1 / (2 x2))] (2300 x1^3 + 1900 x1^2 + 2092 x1 + 60) / (100 x1^3 + 500 x1^2 + 4 x1 + 20) on
// [0, 1]^2 (the bracket is 1 at x2 = 0, its limit). Low fidelity from Xiong, Qian & Wu (2013), "Sequential
// design and analysis of high-accuracy and low-accuracy computer codes", Technometrics 55, 37-46: the mean of f at
// (x1 +- 0.05, x2 + 0.05) and (x1 +- 0.05, max(0, x2 - 0.05)) (as in the SFU library's curretal88explc and
// Emukit's currin.py).
double currin_high(double x1, double x2) {
  const double bracket = x2 > 0 ? 1.0 - std::exp(-1.0 / (2.0 * x2)) : 1.0;
  const double num = ((2300.0 * x1 + 1900.0) * x1 + 2092.0) * x1 + 60.0;
  const double den = ((100.0 * x1 + 500.0) * x1 + 4.0) * x1 + 20.0;
  return bracket * num / den;
}
double currin_low(double x1, double x2) {
  const double down = std::max(0.0, x2 - 0.05);
  return 0.25 * (currin_high(x1 + 0.05, x2 + 0.05) + currin_high(x1 + 0.05, down) + currin_high(x1 - 0.05, x2 + 0.05) +
                 currin_high(x1 - 0.05, down));
}

// Park (1991), "Tuning complex computer codes to data and optimal designs", PhD thesis, University of Illinois
// (function 1, the SFU library's park91a): f(x) = (x1/2) [sqrt(1 + (x2 + x3^2) x4 / x1^2) - 1]
// + (x1 + 3 x4) exp(1 + sin x3) on (0, 1]^4. NB x3 SQUARED: Emukit's park.py has (x2 + x3), its docstring x3^2.
// The first term is evaluated as (sqrt(x1^2 + a) - x1) / 2 with a = (x2 + x3^2) x4, the same number for x1 > 0
// without the cancellation, and its limit sqrt(a)/2 at x1 = 0, so that the whole of [0, 1]^4 can be searched.
// Low fidelity (Xiong, Qian & Wu 2013; SFU park91alc): (1 + sin(x1)/10) f(x) - 2 x1 + x2^2 + x3^2 + 0.5.
double park_high(const std::vector<double>& x) {
  const double a = (x[1] + x[2] * x[2]) * x[3];
  return 0.5 * (std::sqrt(x[0] * x[0] + a) - x[0]) + (x[0] + 3.0 * x[3]) * std::exp(1.0 + std::sin(x[2]));
}
double park_low(const std::vector<double>& x) {
  return (1.0 + std::sin(x[0]) / 10.0) * park_high(x) - 2.0 * x[0] + x[1] * x[1] + x[2] * x[2] + 0.5;
}

namespace {

// ZDT1 (Zitzler, Deb & Thiele 2000) on 6 variables, f1 = x1, f2 = g (1 - sqrt(x1/g)), g = 1 + 9 sum_{i>1} x_i / 5.
std::vector<double> zdt1(const std::vector<double>& x) {
  double s = 0;
  for (std::size_t i = 1; i < x.size(); ++i) s += x[i];
  const double g = 1.0 + 9.0 * s / double(x.size() - 1);
  return {x[0], g * (1.0 - std::sqrt(x[0] / g))};
}

// DTLZ2 (Deb, Thiele, Laumanns & Zitzler 2002, "Scalable multi-objective optimization test problems", Proc. CEC
// 2002, 825-830) with M = 2 objectives on 6 variables: g = sum_{i>=2} (x_i - 1/2)^2 (k = 5 distance variables),
// f1 = (1 + g) cos(x1 pi/2), f2 = (1 + g) sin(x1 pi/2); the front is the quarter of the unit circle (g = 0).
std::vector<double> dtlz2_two(const std::vector<double>& x) {
  double g = 0;
  for (std::size_t i = 1; i < x.size(); ++i) g += (x[i] - 0.5) * (x[i] - 0.5);
  const double a = x[0] * std::numbers::pi / 2.0;
  return {(1.0 + g) * std::cos(a), (1.0 + g) * std::sin(a)};
}

}  // namespace

std::vector<std::string> multifidelity_problem_names() { return {"forrester", "currin", "park", "zdt1_mf", "dtlz2_mf"}; }

MultiFidelityProblem multifidelity_problem(const std::string& name) {
  MultiFidelityProblem p;
  p.name = name;
  if (name == "forrester") {
    p.variables = 1;
    // Emukit's multi-fidelity BO tutorial prices the two levels 1 and 5.
    p.costs = {1.0, 5.0};
    p.optimum = -6.020740055735769;  // f_e(0.757249), golden-section search on f_e (see the test)
    p.optimum_x = {0.757249};
    p.source = "Forrester, Sobester & Keane 2007 (Proc. R. Soc. A 463); low: 0.5 f + 10 (x - 0.5) + 5";
  } else if (name == "currin") {
    // Searched for its MAXIMUM (minimising -f), as in Kandasamy et al. 2016 (MF-GP-UCB): the minimum sits at the
    // corner (0, 1), which a space-filling start finds at once. The maximum is on the edge x2 = 0 (the bracket is
    // within 5e-5 of 1 for x2 < 0.05) at x1 = 0.216667: 13.798722 (golden-section search along the edge).
    p.variables = 2;
    p.costs = {1.0, 10.0};
    p.optimum = -13.798722044728434;
    p.optimum_x = {0.216667, 0.0};
    p.source = "Currin et al. 1991 (JASA 86); low: Xiong, Qian & Wu 2013 (Technometrics 55); maximised";
  } else if (name == "park") {
    // Maximised too (Kandasamy et al. 2016); its minimum 0 is the whole face x1 = x4 = 0. Every partial
    // derivative is positive on [0, 1]^4 except that of the first term in x1, which the second outweighs, so the
    // maximum is the corner (1, 1, 1, 1): (sqrt 3 - 1)/2 + 4 exp(1 + sin 1) = 25.589254.
    p.variables = 4;
    p.costs = {1.0, 10.0};
    p.optimum = -25.589254158606547;
    p.optimum_x = {1.0, 1.0, 1.0, 1.0};
    p.source = "Park 1991 (park91a, x3 squared); low: Xiong, Qian & Wu 2013; maximised";
  } else if (name == "zdt1_mf") {
    // Two-level ZDT1 with a biased cheap level defined here, in the style of Park's low fidelity: each objective
    // f_low,k = (1 + sin(x1)/10) f_k - 0.1 x2 + 0.05, an input-dependent scale (up to +8.4 %) and a shift, so
    // that no single rho maps it onto the full level exactly.
    p.variables = 6;
    p.objectives = 2;
    p.costs = {1.0, 5.0};
    p.reference_point = {1.1, 1.1};
    p.true_hypervolume = 0.1 + 2.0 / 3.0 + 0.11;  // front f2 = 1 - sqrt(f1) against (1.1, 1.1)
    p.source = "ZDT1 (Zitzler, Deb & Thiele 2000), 6 variables; low: (1 + sin(x1)/10) f - 0.1 x2 + 0.05";
  } else if (name == "dtlz2_mf") {
    // Two-objective DTLZ2 with the cheap level made as zdt1_mf's: f_low,k = (1 + sin(x1)/10) f_k - 0.1 x2 + 0.05.
    p.variables = 6;
    p.objectives = 2;
    p.costs = {1.0, 5.0};
    p.reference_point = {1.1, 1.1};
    p.true_hypervolume = 1.1 * 1.1 - std::numbers::pi / 4.0;  // the square less the quarter disc under the front
    p.source = "DTLZ2 (Deb, Thiele, Laumanns & Zitzler 2002), 2 objectives, 6 variables; low: (1 + sin(x1)/10) f - 0.1 x2 + 0.05";
  } else {
    std::string known;
    for (const auto& n : multifidelity_problem_names()) known += (known.empty() ? "" : ", ") + n;
    throw core::InputError("unknown multi-fidelity test problem '" + name + "' (known: " + known + ")");
  }
  return p;
}

std::vector<double> MultiFidelityProblem::evaluate(const std::vector<double>& x, int level) const {
  if (static_cast<int>(x.size()) != variables)
    throw std::invalid_argument(name + ": " + std::to_string(x.size()) + " inputs, expected " +
                                std::to_string(variables));
  if (level < 0 || level >= levels())
    throw std::invalid_argument(name + ": level " + std::to_string(level) + " outside 0.." +
                                std::to_string(levels() - 1));
  for (double v : x)
    if (!(v >= 0.0 && v <= 1.0)) throw std::invalid_argument(name + ": input outside [0, 1]");
  const bool high = level == levels() - 1;
  if (name == "forrester") return {high ? forrester_high(x[0]) : forrester_low(x[0])};
  if (name == "currin") return {-(high ? currin_high(x[0], x[1]) : currin_low(x[0], x[1]))};
  if (name == "park") return {-(high ? park_high(x) : park_low(x))};
  std::vector<double> f = name == "dtlz2_mf" ? dtlz2_two(x) : zdt1(x);
  if (!high)
    for (double& v : f) v = (1.0 + std::sin(x[0]) / 10.0) * v - 0.1 * x[1] + 0.05;
  return f;
}

}  // namespace liftopt::optimizer
