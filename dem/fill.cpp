// Filling: random sequential placement of the media without overlap in the lower part of the mill.
#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "core/error.hpp"
#include "core/units.hpp"
#include "dem/simulate.hpp"
#include "geometry/wall_query.hpp"

namespace liftopt::dem {
namespace {

struct Rng {
  std::uint64_t s;
  double uniform() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

// area of the circular segment of a disc of radius R below the chord y = h (-R <= h <= R)
double segment_area(double R, double h) {
  h = std::clamp(h, -R, R);
  return R * R * std::acos(-h / R) + h * std::sqrt(R * R - h * h);
}

}  // namespace

std::vector<Particle> fill_media(const Scene& scene, std::uint64_t seed) {
  if (scene.media.empty()) return {};
  if (!scene.mill) throw core::InputError("media need a mill to be filled into");
  const geometry::MillGeometry& g = scene.mill->geometry;
  const double R = g.radius_m(), L = g.length_m, mill_volume = core::pi * R * R * L;
  std::vector<Particle> out;
  for (const MediaClass& c : scene.media) {
    const double r = c.diameter_m / 2, v = 4.0 / 3.0 * core::pi * r * r * r;
    const int count = c.count > 0 ? c.count : static_cast<int>(std::llround(c.fill_fraction * mill_volume / v));
    for (int k = 0; k < count; ++k) out.push_back(Particle{r, c.material, core::Vec3::Zero(), core::Vec3::Zero(), core::Vec3::Zero()});
  }
  // largest first: they are the hardest to fit
  std::stable_sort(out.begin(), out.end(), [](const Particle& a, const Particle& b) { return a.radius_m > b.radius_m; });
  double solid = 0, r_max = 0;
  for (const Particle& p : out) solid += 4.0 / 3.0 * core::pi * std::pow(p.radius_m, 3), r_max = std::max(r_max, p.radius_m);
  // start with a region below y_top that holds the media at 25 % solid fraction (random placement
  // finds room quickly there), and raise it when the tries run out
  double y_top = -R;
  while (y_top < R && segment_area(R, y_top) * L * 0.25 < solid) y_top += 0.01 * R;
  const geometry::WallQuery wq(g);
  // hash grid of placed spheres
  const double cell = 2 * r_max;
  auto key = [&](double x, double y, double z) {
    const auto ix = static_cast<std::int64_t>(std::floor(x / cell)) + 1000, iy = static_cast<std::int64_t>(std::floor(y / cell)) + 1000,
               iz = static_cast<std::int64_t>(std::floor(z / cell)) + 1000;
    return (ix * 4096 + iy) * 4096 + iz;
  };
  std::unordered_map<std::int64_t, std::vector<int>> grid;
  Rng rng{seed * 0x2545F4914F6CDD1Dull + 12345};
  std::vector<Particle> placed;
  placed.reserve(out.size());
  for (Particle p : out) {
    const double r = p.radius_m, clear = 0.02 * r;
    bool ok = false;
    for (int tries = 0; !ok; ++tries) {
      if (tries > 0 && tries % 2000 == 0) {
        if (y_top >= R)
          throw core::InputError("cannot place " + std::to_string(out.size()) + " balls in the mill without overlap (placed " +
                                 std::to_string(placed.size()) + "): the fill is too large for the mill volume");
        y_top = std::min(R, y_top + 0.05 * R);
      }
      const double x = -R + 2 * R * rng.uniform(), y = -R + (y_top + R) * rng.uniform();
      const double z = g.periodic_axial ? L * rng.uniform() : r + clear + (L - 2 * (r + clear)) * rng.uniform();
      if (x * x + y * y > (R - r - clear) * (R - r - clear)) continue;
      const core::Vec3 at(x, y, z);
      geometry::WallContacts wc;
      wq.query(at, r + clear, wc);
      if (wc.count > 0) continue;
      bool overlap = false;
      const auto cx = static_cast<std::int64_t>(std::floor(x / cell)), cy = static_cast<std::int64_t>(std::floor(y / cell)),
                 cz = static_cast<std::int64_t>(std::floor(z / cell));
      for (int dx = -1; dx <= 1 && !overlap; ++dx)
        for (int dy = -1; dy <= 1 && !overlap; ++dy)
          for (int dz = -1; dz <= 1 && !overlap; ++dz) {
            double zz = (cz + dz) * cell;
            auto it = grid.find(key((cx + dx) * cell + 0.5 * cell, (cy + dy) * cell + 0.5 * cell, zz + 0.5 * cell));
            if (it == grid.end()) continue;
            for (int q : it->second) {
              const Particle& o = placed[q];
              core::Vec3 d = o.position_m - at;
              const double rr = o.radius_m + r + clear;
              if (d.squaredNorm() < rr * rr) {
                overlap = true;
                break;
              }
            }
          }
      // periodic slices: also test the images across z = 0 / z = L
      if (!overlap && g.periodic_axial)
        for (const Particle& o : placed) {
          for (double shift : {-L, L}) {
            core::Vec3 d = o.position_m - at + core::Vec3(0, 0, shift);
            const double rr = o.radius_m + r + clear;
            if (d.squaredNorm() < rr * rr) overlap = true;
          }
          if (overlap) break;
        }
      if (overlap) continue;
      p.position_m = at;
      grid[key(x, y, z)].push_back(static_cast<int>(placed.size()));
      placed.push_back(p);
      ok = true;
    }
  }
  return placed;
}

}  // namespace liftopt::dem
