#include "objectives/grinding/grinding.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "core/units.hpp"

namespace liftopt::objectives::grinding {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// The batches of the run's window: one per whole revolution (dem/simulate.cpp), or the window when it is shorter.
struct WindowBatches {
  int count = 0;
  double duration_s = 0;
};

WindowBatches window_batches(const dem::RunRecord& run) {
  if (!(run.mill_speed_rad_s > 0) || !(run.measured_time_s > 0)) return {};
  const double period = 2 * core::pi / run.mill_speed_rad_s;
  // the window is a whole number of steps, within half a step of the revolutions asked for: a window of 3
  // revolutions may be 2.99999 of them
  const int whole = static_cast<int>(std::floor(run.measured_time_s / period + 1e-3));
  if (whole < 1) return {1, run.measured_time_s};
  return {whole, period};
}

}  // namespace

GrindResult grind(const Ore& ore, const BreakageKinetics& k, double ore_mass_kg, double net_power_W) {
  GrindResult r;
  r.classes = size_classes(ore);
  r.feed = feed_fractions(ore, r.classes);
  r.kinetics = k;
  r.ore_mass_kg = ore_mass_kg;
  r.net_power_W = net_power_W;
  r.continuous = ore.grind == Ore::Grind::continuous;
  r.capacity_t_h = r.P80_at_feed_rate_m = nan;
  if (!r.continuous) {
    r.time_to_target_s = time_to_passing(k, r.classes, r.feed, ore.target_P80_m, 0.8, ore.max_time_s);
    // kg/s x 3.6 = t/h
    r.grinding_rate_t_h = production_rate(k, r.classes, r.feed, ore.product_size_m) * ore_mass_kg * 3.6;
  } else {
    r.time_to_target_s = residence_time_to_passing(k, r.classes, r.feed, ore.target_P80_m, 0.8, ore.max_time_s);
    if (std::isfinite(r.time_to_target_s) && r.time_to_target_s > 0) r.capacity_t_h = ore_mass_kg / r.time_to_target_s * 3.6;
    if (ore.feed_rate_t_h > 0)
      r.P80_at_feed_rate_m = size_passing(r.classes, solve_continuous_steady(k, r.feed, ore_mass_kg / (ore.feed_rate_t_h / 3.6)), 0.8);
    const double rate_t_h = ore.feed_rate_t_h > 0 ? ore.feed_rate_t_h : r.capacity_t_h;
    r.grinding_rate_t_h = nan;
    if (std::isfinite(rate_t_h) && rate_t_h > 0) {
      const std::vector<double> product = solve_continuous_steady(k, r.feed, ore_mass_kg / (rate_t_h / 3.6));
      r.grinding_rate_t_h = rate_t_h * (passing(r.classes, product, ore.product_size_m) - passing(r.classes, r.feed, ore.product_size_m));
    }
  }
  // J/kg over 3600 J/kg per kWh/t; for a continuous mill P tau / W = P / (feed rate)
  r.specific_energy_kWh_t = net_power_W * r.time_to_target_s / ore_mass_kg / 3600;
  const double span = std::isfinite(r.time_to_target_s) && r.time_to_target_s > 0 ? r.time_to_target_s : ore.max_time_s;
  const std::vector<double> times = {0, span / 8, span / 4, span / 2, span, 2 * span};
  if (!r.continuous) {
    r.states = solve_batch(k, r.feed, times);
  } else {
    for (double tau : times) r.states.push_back({tau, tau > 0 ? solve_continuous_steady(k, r.feed, tau) : r.feed});
  }
  for (const PbmState& s : r.states) r.P80_m.push_back(size_passing(r.classes, s.mass_fraction, 0.8));
  return r;
}

GrindingFigures grinding_figures(const Ore& ore, const CaptureSetup& setup, const dem::RunRecord& run) {
  const auto t0 = std::chrono::steady_clock::now();
  GrindingFigures f;
  f.ore = ore;
  f.setup = setup;
  const SizeClasses classes = size_classes(ore);
  const double P = run.net_power_W.mean;
  f.window = grind(ore, breakage_kinetics(ore, classes, setup, run.collision_energy, run.measured_time_s), setup.ore_mass_kg, P);
  f.collisions = collision_use(setup, run.collision_energy, run.measured_time_s);
  const WindowBatches wb = window_batches(run);
  std::vector<double> rate, energy, time, capacity;
  for (int b = 0; b < wb.count && b < static_cast<int>(run.collision_energy_by_batch.size()); ++b) {
    const BreakageKinetics k = breakage_kinetics(ore, classes, setup, run.collision_energy_by_batch[static_cast<std::size_t>(b)], wb.duration_s);
    f.S_per_s_by_batch.push_back(k.S_per_s);
    const GrindResult g = grind(ore, k, setup.ore_mass_kg, P);
    rate.push_back(g.grinding_rate_t_h);
    energy.push_back(g.specific_energy_kWh_t);
    time.push_back(g.time_to_target_s);
    capacity.push_back(g.capacity_t_h);
  }
  auto estimate = [](double mean, const std::vector<double>& v) {
    dem::Estimate e = dem::batch_means(v);
    e.mean = mean;  // the whole window's figure; the batches give its spread
    if (!std::isfinite(mean)) e.stderr_ = nan;
    return e;
  };
  f.grinding_rate_t_h = estimate(f.window.grinding_rate_t_h, rate);
  f.time_to_target_s = estimate(f.window.time_to_target_s, time);
  f.capacity_t_h = estimate(f.window.capacity_t_h, capacity);
  f.specific_energy_kWh_t = estimate(f.window.specific_energy_kWh_t, energy);
  // the batches' grinds all use the window's mean power: add its relative error in quadrature
  if (std::isfinite(f.specific_energy_kWh_t.stderr_) && P > 0 && std::isfinite(run.net_power_W.stderr_)) {
    const double e = f.specific_energy_kWh_t.mean, se = f.specific_energy_kWh_t.stderr_ / e, sp = run.net_power_W.stderr_ / P;
    f.specific_energy_kWh_t.stderr_ = std::abs(e) * std::sqrt(se * se + sp * sp);
  }
  f.pbm_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

}  // namespace liftopt::objectives::grinding
