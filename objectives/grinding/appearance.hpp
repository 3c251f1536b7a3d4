#pragma once
#include <vector>

#include "objectives/grinding/ore.hpp"

/// Breakage of one event: the JK t10 relation and the t10 -> tn family (objectives/grinding/ore.hpp, Appearance).
namespace liftopt::objectives::grinding {

/// JK breakage index, fraction (not %): t10 = A (1 - exp(-b Ecs)) / 100, Ecs in kWh/t (Napier-Munn et al. 1996).
double t10_of(const Ore& ore, double Ecs_kWh_t);

/// Cumulative fraction of the progeny of a particle of size D finer than x (x <= D) for an event of index t10
/// (ignored by the austin family).
double progeny_passing(const Appearance& a, double x_over_D, double t10);

/// t_n: the progeny fraction finer than D/n.
inline double t_n(const Appearance& a, double n, double t10) { return progeny_passing(a, 1 / n, t10); }

/// What one event does to a particle of class j (of its representative size): the fraction of its mass that
/// leaves the class (`broken`), and where that mass goes, fractions per class summing to 1 over the finer
/// classes (`into[i]`, zero for i <= j).
struct ClassBreakage {
  double broken = 0;
  std::vector<double> into;
};
ClassBreakage class_breakage(const Appearance& a, const SizeClasses& classes, int j, double t10);

}  // namespace liftopt::objectives::grinding
