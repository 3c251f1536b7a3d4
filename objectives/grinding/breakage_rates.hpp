#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/model.hpp"
#include "dem/run_record.hpp"
#include "objectives/grinding/ore.hpp"
#include "objectives/grinding/pbm.hpp"

/// Specific breakage rates S_i from a DEM run's collision-energy spectra: an energy-spectrum method in the line of
/// Datta & Rajamani (2002) and the UFRJ model (Tavares & Carvalho 2009), with a monolayer capture model.
///
/// For a collision of kind q that dissipated E over its life, between a ball of radius R and a second body (a ball of
/// the same radius, or a wall: R_eff = R/2 or R; a ball of radius R_b and an ore particle of radius R_o, when the
/// charge has ore media: see below):
///  1. capture: the ore particles of size d nipped are those where the gap between the two surfaces,
///     h(r) = r^2 / (2 R_eff) (the parabolic approximation of two spheres, or a sphere and a plane), is below d:
///     a disc of radius r_c = min(sqrt(2 R_eff d), R). A monolayer covering a fraction phi of it with particles of
///     size d holds m_c = (phi r_c^2 / (d^2/4)) (rho pi d^3 / 6) = (2/3) pi phi rho d r_c^2, times min(U, 1) for a bed
///     whose voids are part filled.
///  2. sharing: E is shared equally by the captured mass, as if the bed were all of class i (the equal-sharing
///     assumption of the monolayer model): specific energy Ecs = E / m_c, and the event has the JK index
///     t10 = A (1 - exp(-b Ecs)).
///  3. the event removes the fraction f_i(t10) of the captured mass from its class (objectives/grinding/
///     appearance.hpp, class_breakage), its progeny spread over the finer classes by the t10 family.
///     With ore.breakage_probability = fracture_energy (the UFRJ model, ore.hpp FractureEnergy) only the fraction
///     F_i(Ecs) of the captured particles whose fracture energy is below Ecs breaks, each to Tavares' index
///     t10 = A (1 - exp(-b' Ecs / e50_i)): the fraction removed is F_i f_i(t10).
///  4. rate: the class's hold-up is w_i M (M the ore's mass, w_i its class fraction) and a collision nips w_i m_c of
///     it, so S_i = sum over kinds and energy bins of (collisions/s) m_c f_i / M: w_i cancels, first-order kinetics.
/// The appearance b_ij is the mean of the events' progeny weighted by the mass each breaks.
///
/// Where this differs from the cited models (and what is unverified, L): UFRJ breaks a particle when the energy
/// exceeds its fracture energy drawn from an upper-truncated log-normal distribution with damage accumulation.
/// With breakage_probability = t10 (the default) the JK t10 relation does both (a weak event chips a little of every
/// captured particle), so there is no threshold and S_i tends to (A b / 100) f'(0) x (collision power) / M in the
/// weak limit, a Herbst-Fuerstenau energy-specific rate. With fracture_energy the threshold is there, but not the
/// damage accumulation. The spectrum carries no ball size: every ball-ball and ball-wall collision's ball is the
/// charge's number-mean ball. The energy is all the contact dissipated (normal damping and friction), of a DEM
/// without ore between the balls unless the charge has ore media. Rodriguez et al. (2018) correct for collisions
/// that capture nothing; this does not.
/// Ore media (a [[media]] class of kind "ore", placed as DEM particles) are this code's rule, not the cited
/// models': the spectrum is split by pair kind and material pair (dem::EnergyHistogram::
/// counts_by_kind_and_material_pair) and each collision is taken for what it was between. Two balls, or a ball and
/// a wall, nip the ore bed as above. A ball and an ore particle nip the bed between a sphere of radius R_b (the
/// number-mean radius of that ball material's media) and one of radius R_o (that ore material's): step 1's gap
/// r^2 / (2 R_eff) of two spheres, now unequal, R_eff = R_b R_o / (R_b + R_o), the same monolayer capture, with the
/// disc capped at the smaller sphere, r_c = min(sqrt(2 R_eff d), R_b, R_o); the ore particle itself counts as part
/// of the bed, not as one more captured particle. An ore particle against another ore particle or against a wall is
/// no grinding-media nip and is skipped: without a ball in it the monolayer model has no medium whose energy the
/// bed shares, so those collisions break nothing here (a lower bound: the self-breakage of ore on ore is left out).
/// Without ore media, or with a spectrum that has no joint split (an older stored run), every collision of a
/// grinding kind is a ball nip, as before.
namespace liftopt::objectives::grinding {

/// One material of the run's scene as the capture model sees it.
struct CaptureMaterial {
  enum class Role { wall, balls, ore };
  std::string name;
  Role role = Role::wall;   ///< wall: no media of this material (only walls are made of it)
  double radius_m = 0;      ///< number-mean radius of the media of this material (0 for a wall's)
};

/// What the run's spectra are applied to.
struct CaptureSetup {
  double ball_radius_m = 0;     ///< number-mean radius of the grinding balls
  double ore_mass_kg = 0;       ///< the ore hold-up M
  /// Which pair kinds nip ore (ball_plane contacts do not: a test plane is no mill wall).
  std::array<bool, dem::pair_kind_count> grinds{true, true, true, true, false};
  /// By the scene's material index (the spectrum's material pairs). Empty, or without an ore material: every
  /// collision of a grinding kind is a ball nip.
  std::vector<CaptureMaterial> materials;
  bool has_ore_media() const;
};

/// Mass (kg) a collision of kind q between a ball of the charge's mean radius and a ball or a wall nips of a
/// monolayer of particles of size d_m (step 1 above).
double captured_mass_kg(const Ore& ore, const CaptureSetup& setup, dem::PairKind q, double d_m);

/// Mass (kg) a ball of radius R_b nips against an ore particle of radius R_o of a monolayer of particles of size d_m:
/// R_eff = R_b R_o / (R_b + R_o), r_c = min(sqrt(2 R_eff d), R_b, R_o) (the ore-media rule above).
double captured_mass_ball_ore_kg(const Ore& ore, double ball_radius_m, double ore_radius_m, double d_m);

/// Whether `spectrum` has the joint split by kind and material pair for `setup`'s materials and the setup has ore
/// media: only then does breakage_kinetics tell ball-ore, ore-ore and ore-wall collisions from ball nips.
bool uses_material_pairs(const CaptureSetup& setup, const dem::EnergyHistogram& spectrum);

/// How a window's collisions went into the rates, per second of window: ball nips (ball-ball, ball-wall), ball-ore
/// hits, and those that nip nothing (ore-ore, ore-wall, and the kinds that do not grind).
struct CollisionUse {
  bool by_material_pair = false;  ///< uses_material_pairs: else every collision of a grinding kind is a ball nip
  double ball_nips_per_s = 0, ball_ore_per_s = 0, skipped_per_s = 0;
};
CollisionUse collision_use(const CaptureSetup& setup, const dem::EnergyHistogram& spectrum, double window_s);

/// S_i and b_ij from the energy histogram of a window of `window_s` seconds.
BreakageKinetics breakage_kinetics(const Ore& ore, const SizeClasses& classes, const CaptureSetup& setup,
                                   const dem::EnergyHistogram& spectrum, double window_s);

}  // namespace liftopt::objectives::grinding
