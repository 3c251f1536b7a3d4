#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "study/spec.hpp"

/// The charge as the config gives it (size distributions, a mass, a ball filling J, ore by its interstitial filling
/// U) resolved into whole balls per size: what the DEM places.
namespace liftopt::study {

/// One size of one class, with its whole count.
/// The most balls of one size a class may ask for, by count or by amount (as media.*.count's range).
inline constexpr double max_balls_per_size = 5'000'000;

struct ChargeSize {
  std::string media;            ///< the class's name
  std::size_t media_index = 0;  ///< its index in MillSpec::media
  bool ore = false;
  std::string material;
  double diameter_m = 0;
  double fraction_requested = 1;  ///< mass fraction of the class the config asks for this size
  double target_mass_kg = 0;      ///< fraction x the class's mass (0 for a class given by count or fill_fraction)
  int count = 0;                  ///< whole balls placed
  /// The count the amount asks for when it is beyond max_balls_per_size (count is then 0): read_spec refuses it.
  double count_asked = 0;
  double mass_kg = 0;             ///< count x the ball's mass
  double fraction_placed = 1;     ///< mass / the class's placed mass
};

/// Every size of every class, in class order and, within a class, by increasing diameter. A class given by
/// mass_kg, ball_filling_fraction or interstitial_filling gets a target mass M (J: M = J (1 - bed_porosity) pi R^2
/// L rho; U: M = U bed_porosity J_balls pi R^2 L (1 - ore_bed_porosity) rho, J_balls the placed ball bed's
/// filling); its sizes get whole counts by carried rounding, smallest size first: n_i = round((f_i M + c) / m_i)
/// with c the mass left over from the smaller sizes, so each size is within one of its balls of f_i M and the class
/// within half a top-size ball of M. A class given by count keeps it; by fill_fraction, the DEM filler's count.
std::vector<ChargeSize> resolve_charge(const MillSpec& c);

/// The filling J of the ball classes as placed: their solid volume / (1 - bed_porosity) / (pi R^2 L).
double ball_bed_filling(const MillSpec& c);

/// The charge by size as JSON (media, kind, material, diameter_mm, count, mass_kg, fraction_requested,
/// fraction_placed) and as report lines.
nlohmann::json charge_json(const MillSpec& c);
std::string charge_report(const MillSpec& c);

}  // namespace liftopt::study
