#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geometry/profiles.hpp"
#include "dem/settings.hpp"
#include "geometry/validity.hpp"
#include "objectives/grinding/ore.hpp"
#include "study/document.hpp"
#include "study/fidelities.hpp"

/// The mill study: the typed, checked specification of a mill, its charge, the run and the search, independent of
/// the file format it was read from (app/config.cpp reads it from TOML).
namespace liftopt::study {

/// Bed porosity used to turn a bulk fill fraction (the industry's "mill filling", seed 003 Table 2) into the
/// solid ball volume the filler places: solid = bulk x (1 - 0.4), the usual random-packing assumption.
inline constexpr double bed_porosity = 0.4;

/// One material, with the parameters of both contact models (only the chosen model's are required).
struct MaterialSpec {
  std::string name;
  double density_kg_m3 = 0;
  std::optional<double> kn_N_m, ks_N_m;           ///< linear (PFC) model stiffnesses
  std::optional<double> youngs_modulus_Pa;        ///< Hertz-Mindlin (given, or derived from shear modulus)
  std::optional<double> shear_modulus_Pa;
  std::optional<double> poisson_ratio;
  double restitution = 0.5;
  double friction = 0.5;
  double rolling_friction = 0.0;
};

/// One row of the interaction table [interactions."A/B"]: constants of the material pair A/B (either order) that
/// replace the mixing rule's for that pair only (dem/model.hpp: without a row, a pair's friction, restitution and
/// rolling friction are the smaller of the two materials' values, and the linear model's stiffnesses the two
/// materials' in series).
struct InteractionSpec {
  std::string material_a, material_b;  ///< as the file names them; material_a/material_b is the row's key
  std::optional<double> friction, restitution, rolling_friction;
  std::optional<double> kn_N_m, ks_N_m;  ///< linear model only: the pair's own stiffness, used as it is
  /// "A/B" with the two names in sorted order: the pair's name whichever order the file gives.
  std::string pair_name() const { return material_a < material_b ? material_a + "/" + material_b : material_b + "/" + material_a; }
};

/// Voidage of the ore's own bed: ore given as an interstitial filling U fills U x bed_porosity x J x pi R^2 L of
/// bulk volume, of which 1 - ore_bed_porosity is solid (the usual random packing of a crushed feed, as the ball
/// bed's; Austin, Klimpel & Luckie 1984 take 0.4 for both beds).
inline constexpr double ore_bed_porosity = 0.4;

/// One class of the charge: grinding balls or ore, both spheres, of one diameter or a size distribution.
struct MediaSpec {
  std::string name;
  std::string kind = "balls";             ///< "balls" or "ore"
  double diameter_m = 0;                  ///< the one diameter; for a size distribution its largest size
  /// (diameter mm, mass fraction) of a graded class, fractions summing to 1 (empty: one diameter_m)
  std::vector<std::pair<double, double>> size_distribution_mm;
  /// Exactly one of these amounts: count and fill_fraction for one diameter as before; mass_kg (either kind),
  /// ball_filling_fraction (balls) or interstitial_filling (ore) for a distribution or one diameter.
  std::optional<int> count;
  std::optional<double> fill_fraction;    ///< bulk volume fraction of the mill the class fills
  std::optional<double> mass_kg;          ///< total mass of the class
  std::optional<double> ball_filling_fraction;  ///< J: bulk volume of the class's bed over pi R^2 L (voidage bed_porosity)
  std::optional<double> interstitial_filling;   ///< U: fraction of the ball bed's voids the ore fills
  std::string material;
  bool is_ore() const { return kind == "ore"; }
  /// Given the old way (one diameter, count or fill_fraction): the DEM places it as it always has.
  bool classic() const { return size_distribution_mm.empty() && (count || fill_fraction); }
};

struct DrumSpec {
  double diameter_m = 0;
  double length_m = 0;
  double speed_rpm = 0;                ///< resolved from either key
  double speed_fraction_critical = 0;  ///< resolved from either key (critical speed uses the largest ball)
  bool periodic_axial = false;
  std::string shell_material, lid_material;
  /// The inside length of the whole mill a periodic slice stands for (0: not given). It only scales the power
  /// the report prints for the whole mill; the physics of the slice does not depend on it.
  double belly_length_m = 0;
};

/// One row of lifters: the single [lifters] table, or one table of a [[lifters]] array (a hi-lo liner's high
/// or low bars).
struct LiftersSpec {
  /// The row's name in a [[lifters]] array (its keys are lifters.NAME.FIELD); empty for the single [lifters]
  /// table (keys lifters.FIELD).
  std::string name;
  int count = 0;
  std::string profile = "rectangular";
  geometry::LifterProfile shape = geometry::Rectangular{};
  double helical_pitch_m = std::numeric_limits<double>::infinity();
  double first_lifter_angle_rad = 0;
  std::string material;
  double max_height_fraction_of_radius = 0.25;
};

struct ContactSpec {
  std::string model = "hertz_mindlin";  ///< "linear" or "hertz_mindlin"
  bool rolling_friction = true;
};

struct RunSpec {
  /// The DEM's run settings, with the DEM's own defaults (dem/settings.hpp): the config's run.timestep_s (0:
  /// automatic), timestep_safety_factor (timestep_fraction), spinup_revolutions, measured_revolutions, threads,
  /// samples_per_revolution, overlap_limit_fraction, settle_max_s and settle_kinetic_energy_fraction read straight
  /// into it.
  dem::Settings settings;
  /// Seed of the DEM run's random placement; TOML integers are signed 64-bit, so a file holds 0 .. 2^63-1, and a
  /// search sets any 64-bit value directly.
  std::uint64_t seed = 1;
  /// A run whose spin-up and window take more particle-steps than this (or whose settling could, at most
  /// settle_max_s) is refused before it starts, with its expected wall time: 1e10 is about 11 min on one thread
  /// at the rate_particle_steps_per_s_per_thread below, some 30 lab-mill runs (2.7e8 each); the shipped
  /// li2018_slice and bian_573 take 6.9e9 and 5.1e9.
  double max_particle_steps = 1e10;
  /// Largest |energy-balance mismatch| at the end of a run, as a fraction of the walls' work over the window.
  /// Runs of the shipped configs close to 0.2 % (README) and the DEM's own mill test asks for 2 %; 5 % is far
  /// outside that and is what a step beyond the stability limit or lost contacts produce.
  double energy_balance_tolerance = 0.05;
  /// true: a run beyond energy_balance_tolerance is still flagged but does not fail an evaluation of a search.
  bool allow_energy_mismatch = false;
  /// > 0: adaptive run length (dem::simulate's StopTest): settings.measured_revolutions becomes a maximum and the
  /// run stops at a whole revolution once each stop objective (study/evaluation.hpp stop_targets) has a
  /// relative standard error at most this. 0: fixed length.
  double target_relative_stderr = 0;
  /// Where each run.* key given was set ("run.timestep_s" -> "FILE:LINE:COL" or "--set run.timestep_s=0.01"), so
  /// that what is checked only once the charge is placed (study/evaluation.hpp) names the key's position too.
  std::map<std::string, std::string> key_where;
};

/// The speed the run-length estimate assumes: particle-steps per second on one thread (the README measures
/// 1.5e7-2.3e7 on the lab mill; the lower figure, so that the estimate errs long).
inline constexpr double rate_particle_steps_per_s_per_thread = 1.5e7;

/// A design variable of the search: a continuous or integer range, or a list of choices.
struct SearchVariable {
  std::string key;                    ///< e.g. "lifters.height_m"
  enum class Kind { continuous, integer, categorical } kind = Kind::continuous;
  double min = 0, max = 0;            ///< for continuous and integer
  std::vector<std::string> choices;   ///< for categorical: the values as config text ("rectangular" quoted)
  std::vector<Node> choice_values;    ///< for categorical: the typed values a design sets
};

/// An objective and its direction, e.g. "net_power:min".
struct ObjectiveSpec {
  std::string name;
  bool maximize = false;
};

/// [search.evaluator]: a command outside liftopt evaluates each design (study/external_evaluator.hpp).
struct ExternalEvaluatorSpec {
  std::string command;         ///< run with /bin/sh -c in each design's work folder
  double timeout_s = 0;        ///< 0: no time-out
  std::string work_dir;        ///< root of the work folders; "" : ARCHIVE-STEM.runs next to the archive
  std::string version;         ///< the user's own tag for the simulation (deck, model version): part of the identity
  std::vector<std::string> inputs;  ///< more files whose content is part of the identity (decks, templates)
  int stderr_lines = 20;       ///< stderr lines quoted in a failed evaluation's reason
  std::string config_dir;      ///< the config's folder (absolute): {config_dir}, and where relative paths start
};

struct SearchSpec {
  std::vector<SearchVariable> variables;
  std::vector<ObjectiveSpec> objectives;
  int initial_designs = 8;
  int batch = 2;
  int budget = 24;
  /// Hypervolume reference point, one value per objective in its own unit and direction (a maximised
  /// objective's value is its worst acceptable one); empty: fixed from the initial design.
  std::vector<double> reference_point;
  /// search.target_relative_stderr: the precision of every searched objective's runs (0: not given), and per
  /// objective (its table form); either replaces run.target_relative_stderr for the objectives it covers.
  double target_relative_stderr = 0;
  std::map<std::string, double> objective_target_relative_stderr;
  /// [search.evaluator]: given, the designs are evaluated by an outside command instead of liftopt's DEM, and
  /// the objectives may have names of the user's own (with `units`).
  std::optional<ExternalEvaluatorSpec> evaluator;
  std::map<std::string, std::string> units;  ///< search.units: objective name -> unit, for names liftopt does not know
  /// [search.fidelities]: the fidelity levels, cheapest first (empty: a single-fidelity search).
  std::vector<FidelityLevelSpec> fidelities;
  /// search.fidelities.rule: how a multi-fidelity search chooses each run's level (optimizer::FidelityRule).
  std::string fidelity_rule = "design_then_level";
  /// search.fidelities.cheap_cpu_share_max: the cheaper levels' most share of the CPU seconds.
  double cheap_cpu_share_max = 0.5;
};

/// A whole mill study, checked: the mill, its lifters and charge, the contact model, the run and the search.
struct MillSpec {
  std::string path;  ///< the file it was read from (for messages)
  DrumSpec mill;
  /// The lifter rows, at least one: the single [lifters] table (or its absence: a plain shell) is one row without
  /// a name; a [[lifters]] array gives one named row per table, numbered in file order.
  std::vector<LiftersSpec> lifter_rows{LiftersSpec{}};
  bool lifter_rows_given = false;  ///< true: the config has a [[lifters]] array (keys lifters.NAME.FIELD)
  std::vector<MediaSpec> media;
  std::map<std::string, MaterialSpec> materials;
  std::vector<InteractionSpec> interactions;  ///< at most one row per material pair
  ContactSpec contact;
  RunSpec run;
  /// The ore the grinding figures are computed for ([ore]; its defaults when the table is absent).
  objectives::grinding::Ore ore;
  bool ore_given = false;  ///< the config has an [ore] table (only then is the ore part of a run's identity)
  SearchSpec search;
  std::vector<std::string> warnings;  ///< legal but suspicious values

  /// The mill's walls as the geometry layer sees them (lifter density from the lifter material).
  geometry::MillGeometry mill_geometry() const;
  double largest_ball_diameter_m() const;
  /// Bulk fill of the charge: solid ball volume over the mill volume pi R^2 L, divided by 1 - bed_porosity
  /// (fill_fraction media count as given), plus the ore's bulk volume beyond the ball bed's voids (ore within
  /// them adds none).
  double bulk_fill_fraction() const;
  /// The limits the layout is checked against: largest ball, each row's max_height_fraction_of_radius.
  geometry::ValidityLimits validity_limits() const;
  /// Lifters in every row.
  int lifter_count() const;
  /// The row called `name` (a [[lifters]] row's name), or nullptr.
  const LiftersSpec* find_lifter_row(const std::string& name) const;
  /// Where the run.* `key` was set (RunSpec::key_where), else the file: the head of a message on that key.
  std::string where(const std::string& key) const;
};

/// The objective names liftopt knows, with their units.
const std::vector<std::pair<std::string, std::string>>& known_objectives();

}  // namespace liftopt::study
