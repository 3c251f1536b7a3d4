#include "study/charge.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/text.hpp"
#include "core/units.hpp"

namespace liftopt::study {
namespace {

double mill_volume_m3(const MillSpec& c) {
  const double R = c.mill.diameter_m / 2;
  return core::pi * R * R * c.mill.length_m;
}

double sphere_volume_m3(double d) { return 4.0 / 3.0 * core::pi * std::pow(d / 2, 3); }

/// The sizes of one class. `j_balls`: the placed ball bed's filling (for ore given by interstitial_filling).
std::vector<ChargeSize> resolve_class(const MillSpec& c, std::size_t index, double j_balls) {
  const MediaSpec& m = c.media[index];
  const auto mat = c.materials.find(m.material);
  const double rho = mat == c.materials.end() ? 0 : mat->second.density_kg_m3;
  const double V = mill_volume_m3(c);
  std::vector<std::pair<double, double>> sizes;  // (diameter m, mass fraction), increasing diameter
  for (const auto& [d_mm, f] : m.size_distribution_mm) sizes.emplace_back(d_mm / 1000, f);
  if (sizes.empty()) sizes.emplace_back(m.diameter_m, 1.0);
  std::sort(sizes.begin(), sizes.end());
  std::vector<ChargeSize> out;
  for (const auto& [d, f] : sizes) {
    ChargeSize s;
    s.media = m.name, s.media_index = index, s.ore = m.is_ore(), s.material = m.material, s.diameter_m = d, s.fraction_requested = f;
    out.push_back(s);
  }
  if (m.count) {
    out[0].count = *m.count;
  } else if (m.fill_fraction) {
    // as the DEM filler counts a fill_fraction class (dem/fill.cpp): the solid volume over one ball's, rounded
    const double r = m.diameter_m / 2, v = 4.0 / 3.0 * core::pi * r * r * r;
    const double R = c.mill.diameter_m / 2;
    out[0].count = static_cast<int>(std::llround(*m.fill_fraction * (1 - bed_porosity) * (core::pi * R * R * c.mill.length_m) / v));
  } else {
    double M = 0;
    if (m.mass_kg) M = *m.mass_kg;
    else if (m.ball_filling_fraction) M = *m.ball_filling_fraction * (1 - bed_porosity) * V * rho;
    else if (m.interstitial_filling) M = *m.interstitial_filling * bed_porosity * j_balls * V * (1 - ore_bed_porosity) * rho;
    // carried rounding, smallest size first: what a size's rounding leaves over (at most half its ball) goes to
    // the next larger size, so the class's total is off by at most half a top-size ball
    double carry = 0;
    for (ChargeSize& s : out) {
      const double ball = rho * sphere_volume_m3(s.diameter_m);
      s.target_mass_kg = s.fraction_requested * M;
      const double want = s.target_mass_kg + carry;
      // in double first: an amount of fine ore can ask for more spheres than an int holds
      const double n = ball > 0 ? std::max(0.0, std::round(want / ball)) : 0;
      if (n > max_balls_per_size) {
        s.count_asked = n;  // refused by the config reader, before any DEM time
        s.count = 0;
      } else {
        s.count = static_cast<int>(n);
      }
      carry = want - n * ball;
    }
  }
  double total = 0;
  for (ChargeSize& s : out) total += s.mass_kg = s.count * rho * sphere_volume_m3(s.diameter_m);
  for (ChargeSize& s : out) s.fraction_placed = total > 0 ? s.mass_kg / total : 0;
  return out;
}

double bed_filling_of(const MillSpec& c, const std::vector<ChargeSize>& sizes) {
  double solid = 0;
  for (const ChargeSize& s : sizes)
    if (!s.ore) solid += s.count * sphere_volume_m3(s.diameter_m);
  return solid / (1 - bed_porosity) / mill_volume_m3(c);
}

}  // namespace

std::vector<ChargeSize> resolve_charge(const MillSpec& c) {
  // the balls first: ore given by its interstitial filling needs the ball bed they make
  std::vector<std::vector<ChargeSize>> by_class(c.media.size());
  std::vector<ChargeSize> balls;
  for (std::size_t i = 0; i < c.media.size(); ++i)
    if (!c.media[i].is_ore()) {
      by_class[i] = resolve_class(c, i, 0);
      balls.insert(balls.end(), by_class[i].begin(), by_class[i].end());
    }
  const double j = bed_filling_of(c, balls);
  for (std::size_t i = 0; i < c.media.size(); ++i)
    if (c.media[i].is_ore()) by_class[i] = resolve_class(c, i, j);
  std::vector<ChargeSize> out;
  for (const auto& sizes : by_class) out.insert(out.end(), sizes.begin(), sizes.end());
  return out;
}

double ball_bed_filling(const MillSpec& c) { return bed_filling_of(c, resolve_charge(c)); }

nlohmann::json charge_json(const MillSpec& c) {
  nlohmann::json out = nlohmann::json::array();
  for (const ChargeSize& s : resolve_charge(c))
    out.push_back({{"media", s.media},
                   {"kind", s.ore ? "ore" : "balls"},
                   {"material", s.material},
                   {"diameter_mm", s.diameter_m * 1e3},
                   {"count", s.count},
                   {"mass_kg", s.mass_kg},
                   {"fraction_requested", s.fraction_requested},
                   {"fraction_placed", s.fraction_placed}});
  return out;
}

std::string charge_report(const MillSpec& c) {
  const auto g = [](double x) { return core::format_general(x, 4); };
  std::ostringstream os;
  const std::vector<ChargeSize> sizes = resolve_charge(c);
  os << "  charge by size (mass fraction of its class requested -> placed), ball bed J = " << g(100 * bed_filling_of(c, sizes))
     << " % of the mill volume (voidage " << g(bed_porosity) << "):\n";
  for (const ChargeSize& s : sizes)
    os << "    " << s.media << " (" << (s.ore ? "ore" : "balls") << ", " << s.material << "): " << g(s.diameter_m * 1e3) << " mm x "
       << s.count << " = " << g(s.mass_kg) << " kg, " << g(100 * s.fraction_requested) << " % -> " << g(100 * s.fraction_placed)
       << " %\n";
  return os.str();
}

}  // namespace liftopt::study
