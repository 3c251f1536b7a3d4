#include "objectives/grinding/breakage_rates.hpp"

#include <algorithm>
#include <cmath>

#include "core/units.hpp"
#include "objectives/grinding/appearance.hpp"

namespace liftopt::objectives::grinding {

namespace {

/// A monolayer of particles of size d in the gap r^2 / (2 R_eff) out to r_c = min(sqrt(2 R_eff d), r_max) (step 1).
double monolayer_mass_kg(const Ore& ore, double R_eff, double r_max, double d) {
  const double rc2 = std::min(2 * R_eff * d, r_max * r_max);
  // particles: phi pi rc^2 / (pi d^2 / 4) of them, each rho pi d^3 / 6
  const double per_particle = ore.density_kg_m3 * core::pi * d * d * d / 6;
  const double count = ore.monolayer_packing * rc2 * 4 / (d * d);
  return count * per_particle * std::min(1.0, ore.interstitial_filling);
}

using Role = CaptureMaterial::Role;

/// What a collision of kind q between materials a and b (a wall contact: a the particle's) is to the capture model.
enum class Nip { ball, ball_ore, none };
Nip nip_of(const CaptureSetup& s, int q, int a, int b) {
  const bool a_ore = s.materials[static_cast<std::size_t>(a)].role == Role::ore;
  const bool b_ore = s.materials[static_cast<std::size_t>(b)].role == Role::ore;
  if (q != static_cast<int>(dem::PairKind::ball_ball)) return a_ore ? Nip::none : Nip::ball;
  if (!a_ore && !b_ore) return Nip::ball;
  return a_ore != b_ore ? Nip::ball_ore : Nip::none;
}

}  // namespace

bool CaptureSetup::has_ore_media() const {
  return std::any_of(materials.begin(), materials.end(), [](const CaptureMaterial& m) { return m.role == Role::ore; });
}

double captured_mass_kg(const Ore& ore, const CaptureSetup& s, dem::PairKind q, double d) {
  const double R = s.ball_radius_m;
  const double R_eff = q == dem::PairKind::ball_ball ? R / 2 : R;
  return monolayer_mass_kg(ore, R_eff, R, d);
}

double captured_mass_ball_ore_kg(const Ore& ore, double R_b, double R_o, double d) {
  if (!(R_b > 0) || !(R_o > 0)) return 0;
  return monolayer_mass_kg(ore, R_b * R_o / (R_b + R_o), std::min(R_b, R_o), d);
}

bool uses_material_pairs(const CaptureSetup& s, const dem::EnergyHistogram& h) {
  const std::size_t nm = s.materials.size();
  if (!s.has_ore_media() || h.material_count != static_cast<int>(nm)) return false;
  for (const auto& by_pair : h.counts_by_kind_and_material_pair)
    if (by_pair.size() != nm * nm) return false;
  return true;
}

CollisionUse collision_use(const CaptureSetup& s, const dem::EnergyHistogram& h, double window_s) {
  CollisionUse u;
  if (!(window_s > 0)) return u;
  const auto total = [](const std::vector<std::uint64_t>& counts) {
    std::uint64_t n = 0;
    for (const std::uint64_t c : counts) n += c;
    return static_cast<double>(n);
  };
  u.by_material_pair = uses_material_pairs(s, h);
  const int nm = h.material_count;
  for (int q = 0; q < dem::pair_kind_count; ++q) {
    const bool grinds = s.grinds[static_cast<std::size_t>(q)];
    if (!u.by_material_pair) {
      (grinds ? u.ball_nips_per_s : u.skipped_per_s) += total(h.counts[static_cast<std::size_t>(q)]) / window_s;
      continue;
    }
    const auto& pairs = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)];
    for (int a = 0; a < nm; ++a)
      for (int b = 0; b < nm; ++b) {
        const double n = total(pairs[static_cast<std::size_t>(a * nm + b)]) / window_s;
        const Nip nip = grinds ? nip_of(s, q, a, b) : Nip::none;
        (nip == Nip::ball ? u.ball_nips_per_s : nip == Nip::ball_ore ? u.ball_ore_per_s : u.skipped_per_s) += n;
      }
  }
  return u;
}

BreakageKinetics breakage_kinetics(const Ore& ore, const SizeClasses& c, const CaptureSetup& s,
                                   const dem::EnergyHistogram& h, double window_s) {
  const int n = c.size();
  BreakageKinetics k;
  k.S_per_s.assign(static_cast<std::size_t>(n), 0.0);
  k.b.assign(static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(n), 0.0));
  if (!(window_s > 0) || !(s.ore_mass_kg > 0) || !(s.ball_radius_m > 0)) return k;
  constexpr double J_per_kg_per_kWh_t = 3.6e6 / 1000;
  // With ore media, what each kind's collisions were between: the ball nips of a kind pooled into one histogram
  // (they all nip with the mean ball), and per ball-ore material pair its own histogram and radii. Ore-ore and
  // ore-wall pairs are left out (the header's rule).
  struct BallOre {
    std::vector<std::uint64_t> counts;
    double ball_radius_m = 0, ore_radius_m = 0;
  };
  const bool by_pair = uses_material_pairs(s, h);
  std::array<std::vector<std::uint64_t>, dem::pair_kind_count> ball_nips;
  std::vector<BallOre> ball_ore;
  if (by_pair) {
    const int nm = h.material_count;
    const auto pool = [](std::vector<std::uint64_t>& into, const std::vector<std::uint64_t>& counts) {
      if (into.size() < counts.size()) into.resize(counts.size(), 0);
      for (std::size_t bin = 0; bin < counts.size(); ++bin) into[bin] += counts[bin];
    };
    for (int q = 0; q < dem::pair_kind_count; ++q) {
      const auto& pairs = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)];
      for (int a = 0; a < nm; ++a)
        for (int b = 0; b < nm; ++b) {
          const auto& counts = pairs[static_cast<std::size_t>(a * nm + b)];
          if (counts.empty()) continue;
          const CaptureMaterial& ma = s.materials[static_cast<std::size_t>(a)];
          const CaptureMaterial& mb = s.materials[static_cast<std::size_t>(b)];
          const Nip nip = nip_of(s, q, a, b);
          if (nip == Nip::ball) {
            pool(ball_nips[static_cast<std::size_t>(q)], counts);
          } else if (nip == Nip::ball_ore) {
            const CaptureMaterial& ball = ma.role == Role::ore ? mb : ma;
            const CaptureMaterial& ore_medium = ma.role == Role::ore ? ma : mb;
            // a ball material without a radius of its own (not expected from a config) takes the charge's mean
            ball_ore.push_back({counts, ball.radius_m > 0 ? ball.radius_m : s.ball_radius_m, ore_medium.radius_m});
          }
        }
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    const double d = c.representative_m(j);
    double broken_mass_rate = 0;  // kg/s leaving class j, were the whole hold-up of class j
    std::vector<double> into(static_cast<std::size_t>(n), 0.0);
    // the events of one histogram whose collisions each nip mc of class j
    const auto add_events = [&](const std::vector<std::uint64_t>& counts, const double mc) {
      if (!(mc > 0)) return;
      for (std::size_t bin = 0; bin < counts.size(); ++bin) {
        if (counts[bin] == 0) continue;
        // the bin's geometric centre (bin 0 also holds everything below lo: negligible energies)
        const double E = h.lo_J * std::pow(10.0, (static_cast<double>(bin) + 0.5) / h.bins_per_decade);
        const double rate = static_cast<double>(counts[bin]) / window_s;
        const double e = E / mc;  // J/kg on each captured particle (equal sharing)
        // t10: every captured particle is hit to the JK index; fracture_energy: the fraction F_j(e) whose fracture
        // energy is below e breaks, each to Tavares' index t10 = A (1 - exp(-b' e / e50_j)) (ore.hpp)
        double selected = 1, t10 = 0;
        if (ore.breakage_probability == Ore::BreakageProbability::fracture_energy) {
          selected = ore.fracture.broken_fraction(e, d);
          t10 = ore.A_percent / 100 * -std::expm1(-ore.fracture.b_prime * e / ore.fracture.median_J_kg(d));
        } else {
          t10 = t10_of(ore, e / J_per_kg_per_kWh_t);
        }
        if (!(selected > 0)) continue;
        const ClassBreakage cb = class_breakage(ore.appearance, c, j, t10);
        const double w = rate * mc * selected * cb.broken;
        broken_mass_rate += w;
        for (int i = j + 1; i < n; ++i) into[static_cast<std::size_t>(i)] += w * cb.into[static_cast<std::size_t>(i)];
      }
    };
    for (int q = 0; q < dem::pair_kind_count; ++q) {
      if (!s.grinds[static_cast<std::size_t>(q)]) continue;
      const auto& counts = by_pair ? ball_nips[static_cast<std::size_t>(q)] : h.counts[static_cast<std::size_t>(q)];
      add_events(counts, captured_mass_kg(ore, s, static_cast<dem::PairKind>(q), d));
    }
    if (s.grinds[static_cast<std::size_t>(dem::PairKind::ball_ball)])
      for (const BallOre& p : ball_ore) add_events(p.counts, captured_mass_ball_ore_kg(ore, p.ball_radius_m, p.ore_radius_m, d));
    k.S_per_s[static_cast<std::size_t>(j)] = broken_mass_rate / s.ore_mass_kg;
    if (broken_mass_rate > 0) {
      for (int i = j + 1; i < n; ++i) k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = into[static_cast<std::size_t>(i)] / broken_mass_rate;
    } else {
      // no event: the weak-limit shape, so that b stays a distribution (it multiplies S_j = 0)
      const ClassBreakage cb = class_breakage(ore.appearance, c, j, 0.0);
      for (int i = j + 1; i < n; ++i) k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = cb.into[static_cast<std::size_t>(i)];
    }
  }
  return k;
}

}  // namespace liftopt::objectives::grinding
