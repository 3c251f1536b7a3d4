#pragma once
#include <vector>

#include "dem/estimate.hpp"
#include "dem/run_record.hpp"
#include "objectives/grinding/breakage_rates.hpp"
#include "objectives/grinding/ore.hpp"
#include "objectives/grinding/pbm.hpp"

/// From breakage kinetics to what a metallurgist asks of a mill: the batch grind of the ore's feed, P80 against
/// time, the time and specific energy to the target P80, and the rate of production of fines.
namespace liftopt::objectives::grinding {

/// One grind: batch, or the steady state of a continuous, perfectly mixed mill (Ore::grind).
struct GrindResult {
  bool continuous = false;
  SizeClasses classes;
  std::vector<double> feed;                 ///< mass fractions per class at t = 0
  BreakageKinetics kinetics;
  double ore_mass_kg = 0, net_power_W = 0;
  /// Time to the target P80, s: the batch time, or (continuous) the mean residence time whose product has it (NaN:
  /// not reached by ore.max_time_s); specific energy to it, net power x time / ore mass, kWh/t (continuous: net
  /// power / feed rate, the same quotient).
  double time_to_target_s = 0, specific_energy_kWh_t = 0;
  /// Production of material finer than ore.product_size, t/h. Batch: at the start of the grind (from the feed).
  /// Continuous: at the steady state, feed rate x (fraction finer in the product - in the feed), at
  /// ore.feed_rate_t_h when given, else at the capacity.
  double grinding_rate_t_h = 0;
  /// continuous: the feed rate whose product has the target P80, ore hold-up / time_to_target_s, t/h (NaN when not
  /// reached); batch: NaN.
  double capacity_t_h = 0;
  /// continuous with ore.feed_rate_t_h: the product's P80 at that feed rate, m (NaN otherwise, or within the pan).
  double P80_at_feed_rate_m = 0;
  /// at 0 and 1/8, 1/4, 1/2, 1, 2 x the time to target (or max_time_s): the batch at that time, or (continuous) the
  /// steady product at that mean residence time
  std::vector<PbmState> states;
  std::vector<double> P80_m;                ///< per state (NaN within the pan)
};

/// The batch grind of `ore` with kinetics `k`, `ore_mass_kg` of ore drawing `net_power_W`.
GrindResult grind(const Ore& ore, const BreakageKinetics& k, double ore_mass_kg, double net_power_W);

/// The grinding figures of a DEM run: the grind of the whole window's spectra, and standard errors from the grind
/// of each batch's spectra (batch means; the specific energy adds the net power's relative error in quadrature).
struct GrindingFigures {
  Ore ore;
  CaptureSetup setup;
  GrindResult window;
  dem::Estimate grinding_rate_t_h, specific_energy_kWh_t, time_to_target_s, capacity_t_h;
  std::vector<std::vector<double>> S_per_s_by_batch;
  CollisionUse collisions;                  ///< how the window's collisions went into the rates
  double pbm_wall_s = 0;                    ///< wall time of every grind above (the PBM's cost)
};
GrindingFigures grinding_figures(const Ore& ore, const CaptureSetup& setup, const dem::RunRecord& run);

}  // namespace liftopt::objectives::grinding
