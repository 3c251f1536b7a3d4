#include "objectives/grinding/appearance.hpp"

#include <algorithm>
#include <cmath>

namespace liftopt::objectives::grinding {

double t10_of(const Ore& ore, double Ecs_kWh_t) {
  return ore.A_percent / 100 * -std::expm1(-ore.b_t_kWh * std::max(0.0, Ecs_kWh_t));
}

double progeny_passing(const Appearance& a, double y, double t10) {
  if (!(y > 0)) return 0;
  if (y >= 1) return 1;
  if (a.family == Appearance::Family::austin) return a.phi * std::pow(y, a.gamma) + (1 - a.phi) * std::pow(y, a.beta);
  // 1 - (1 - t10)^((10 y)^beta), written with log1p/expm1 so that a weak event (t10 ~ 1e-9) keeps its digits
  const double t = std::clamp(t10, 0.0, 1.0 - 1e-15);
  return -std::expm1(std::pow(10 * y, a.beta) * std::log1p(-t));
}

ClassBreakage class_breakage(const Appearance& a, const SizeClasses& c, int j, double t10) {
  const int n = c.size();
  ClassBreakage r;
  r.into.assign(static_cast<std::size_t>(n), 0.0);
  if (j + 1 >= n) return r;  // the pan does not break
  const auto x = [&](int i) { return c.upper_m[static_cast<std::size_t>(i)]; };
  // Austin's B is normalised to the broken mass and measured from the parent class's lower bound (B = 1 there:
  // Austin, Klimpel & Luckie 1984, B_{j+1,j} = 1); the t10 family from the parent's representative size, where
  // the progeny above the lower bound stays in the class (unbroken).
  const bool austin = a.family == Appearance::Family::austin;
  const double D = austin ? c.lower_m(j) : c.representative_m(j);
  // a vanishing event has the shape of its weak limit (t10 -> 0): evaluate it at a small t10 and renormalise
  const double t = austin ? 0 : std::max(t10, 1e-9);
  const double below = progeny_passing(a, c.lower_m(j) / D, t);
  // How much of the parent breaks comes from the event's energy in either family (t10 = A (1 - exp(-b Ecs))):
  // the mass leaving the class, t_n at n = D / lower bound of the t10 family with beta = 1 (Austin's B only
  // spreads that mass over the finer classes; an energy-independent broken fraction would make S count
  // collisions, whatever their energy).
  const Appearance t10_family{Appearance::Family::rosin_rammler, 1.0, 0.0, 0.0};
  const double broken_fraction =
      austin ? progeny_passing(t10_family, c.lower_m(j) / c.representative_m(j), t10) : progeny_passing(a, c.lower_m(j) / D, t10);
  r.broken = t10 > 0 ? broken_fraction : 0.0;
  if (!(below > 0)) return r;
  for (int i = j + 1; i < n; ++i) {
    const double hi = progeny_passing(a, x(i) / D, t);
    const double lo = i + 1 < n ? progeny_passing(a, x(i + 1) / D, t) : 0.0;
    r.into[static_cast<std::size_t>(i)] = (hi - lo) / below;
  }
  return r;
}

}  // namespace liftopt::objectives::grinding
