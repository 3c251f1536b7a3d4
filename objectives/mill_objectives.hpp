#pragma once
#include <optional>
#include <string>
#include <vector>

#include "dem/run_record.hpp"
#include "geometry/profiles.hpp"
#include "objectives/grinding/grinding.hpp"

/// What the search optimises, computed from a DEM run (DESIGN.md section 4). Every figure is over the measured
/// window only, with a standard error from batch means over whole revolutions.
namespace liftopt::objectives {

using dem::Estimate;

/// Tunable definitions of the derived objectives (documented in the README, "How to read the objectives").
struct ObjectiveSettings {
  /// A collision that dissipates more than this counts towards impact_energy_rate_W (a breakage threshold).
  double impact_energy_threshold_J = 1e-3;
  /// A ball is in free flight when its contact-free interval lasts at least the time it takes to fall this many
  /// of its own diameters from rest, sqrt(2 k d / g): 4 diameters (90 ms for a 10 mm ball) is long enough that
  /// bounces in the cascading layer and balls that roll off a slow lifter onto the charge do not count, and short
  /// against a cataracting flight (0.15-0.4 s in a lab mill). A physical time, so independent of the time step.
  double free_flight_diameters = 4.0;
  /// Airborne mass fraction from which the regime is called cataracting.
  double cataracting_threshold = 0.03;
  /// Toe and shoulder of the bed (objectives/charge_profile.hpp): the shell layer starts at the lifter tips and is
  /// this many volume-weighted mean ball diameters thick; two hold a packed layer of every size of a mixed
  /// charge and still end the layer well inside the bed (85 mm deep at the bottom of the lab mill).
  double bed_layer_diameters = 2.0;
  /// The bed covers the layer where its time-mean solid fraction is at least this fraction of the bed's packed
  /// solid fraction: half is the middle of the step from packed bed to bare liner, far above what the balls
  /// carried in the pockets or in flight leave in the layer on average.
  double bed_threshold_fraction = 0.5;
  /// Angular bin of the layer's solid-fraction profile, deg.
  double bed_bin_deg = 5.0;
};

/// The flow regimes of Yang et al. (2008), as named in seed 000 section 4.
enum class Regime { slipping, slumping, rolling, cascading, cataracting, centrifuging };
std::string_view regime_name(Regime r);

/// Contact-force statistics of one pair class (seed 003 section 3.3).
struct ForceStats {
  double mean_normal_N = 0, p95_normal_N = 0, p99_normal_N = 0;
  double mean_tangential_N = 0, p95_tangential_N = 0, p99_tangential_N = 0;
  double tangential_over_normal = 0;  ///< mean Ft / mean Fn
  std::uint64_t samples = 0;
};

/// Load on one lifter (wear indicator).
struct LifterWear {
  double mean_force_N = 0, peak_force_N = 0;
  std::vector<double> mean_force_by_revolution_N;  ///< the mean force of each whole revolution (its spread)
  double impact_power_W = 0;              ///< dissipation on the lifter per second
  double impact_power_per_face_area_W_m2 = 0;  ///< the same per unit exposed face area
};

/// One log-spaced bin of the collision-energy spectrum.
struct SpectrumBin {
  double lower_J = 0, upper_J = 0;
  double collisions_per_s = 0;            ///< all pair kinds
};

/// The collisions of one material pair (e.g. "steel/ore", a wall's pair "liner/steel"; names in material order).
struct MaterialPairCollisions {
  std::string pair;
  double collisions_per_s = 0;            ///< finished in the window (the histogram: complete)
  double collisions_per_s_stderr = NAN;   ///< its standard error over whole revolutions (NaN under 2)
  std::vector<SpectrumBin> spectrum;      ///< the pair's share of collision_spectrum, same bins
  /// Mean energy one collision of the pair dissipated over its life, from the collision log (batch means over
  /// revolutions by the collision's start): the pair's milling rate per contact.
  Estimate milling_rate_J_per_contact;
  Estimate impact_energy_rate_W;          ///< the pair's share of impact_energy_rate_W (the collision log)
};

/// Every objective and diagnostic of one DEM run.
struct MillObjectives {
  Estimate net_power_W;                   ///< P = omega T (seed 003 eq 5)
  Estimate net_power_work_W;              ///< from the work of the walls (seed 000 eqs 1-2)
  Estimate kinetic_energy_J;              ///< translational + rotational (seed 000 eq 3)
  /// Seed 001 eq 9, read as: energy dissipated in contacts in the window / contacts begun in the window.
  Estimate milling_rate_J_per_contact;
  Estimate impact_energy_rate_W;          ///< dissipation of collisions above the threshold, per second
  Estimate cataracting_fraction;          ///< time-mean mass fraction in free flight
  Estimate rigid_fraction;                ///< time-mean mass fraction turning with the shell
  /// Ends of the bed on the shell (objectives/charge_profile.hpp; Powell & McBride 2004's departure shoulder and
  /// bulk toe): the shoulder is where the packed charge leaves the shell, the toe where the bed's free surface,
  /// the cascading stream, meets it again; both where the time-mean solid fraction in a layer two mean ball
  /// diameters thick inside the lifter tips crosses half the bed's packed solid fraction. Counter-clockwise (the
  /// turning direction) from the 3 o'clock position, in [0, 360) deg: the bottom is 270, a shoulder above the
  /// horizontal is 0-90, the toe typically 200-250. NaN when the layer is covered all round (centrifuging).
  Estimate shoulder_angle_deg, toe_angle_deg;
  Estimate charge_angle_deg;              ///< angle of the charge's centre of mass, same convention (270 = at rest)
  Estimate relative_lifting_height;       ///< seed 001 Fig. 11: lift of the media / lifter height (NaN without lifters)
  Regime regime = Regime::rolling;
  std::string regime_reason;              ///< the measured figures that decided it
  ForceStats forces_ball_ball, forces_ball_wall;
  std::vector<LifterWear> lifters;
  std::vector<SpectrumBin> collision_spectrum;
  /// The collision records split by material pair, every pair with a collision, in material order.
  std::vector<MaterialPairCollisions> collisions_by_material_pair;
  double contacts_per_s = 0;              ///< contacts begun per second, all kinds
  double contacts_per_s_stderr = NAN;     ///< its standard error over the batches (NaN under 2 revolutions)
  /// Grinding (objectives/grinding): the batch grind of the ore with breakage rates from the collision spectra;
  /// NaN without grinding balls. Production of ore finer than ore.product_size at the start of the grind, t/h
  /// (of the simulated charge: a periodic slice's, a lab mill's); specific energy to the target P80, kWh/t.
  Estimate grinding_rate_t_h{NAN, NAN, 0};
  Estimate specific_energy_kWh_t{NAN, NAN, 0};
  std::optional<grinding::GrindingFigures> grinding;
};

/// Objectives of a finished run of `scene` (its materials give the masses, its mill the geometry).
MillObjectives compute_objectives(const dem::RunRecord& run, const dem::Scene& scene,
                                  const ObjectiveSettings& settings = {});

}  // namespace liftopt::objectives
