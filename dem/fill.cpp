// Filling: the media deposited without overlap, bottom up, as a packed bed in the lower part of the mill.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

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

}  // namespace

// Sequential deposition (a packed fill): the balls are placed one after another, each at the lowest of
// deposition_tries (128) random columns (x, z) where it can rest: on the shell's floor or on the balls already placed
// below it, lifted further where that spot overlaps a lifter or a lid, always 2 % of its radius clear of every wall
// and ball. Choosing the lowest of several columns fills the pockets of the bed first, so the charge is built
// bottom up as a bed near its settled density (0.40 solid below the top of the bed on the lab mill, against the 25 %
// of its region the random placement in the air filled) and the DEM settling only has to close the small gaps and let balls that
// rest on a single neighbour roll into a pocket, not to let the whole charge fall and bounce. The order of the
// sizes is a seeded shuffle, so a graded charge starts mixed, as a random placement left it.
std::vector<Particle> fill_media(const Scene& scene, std::uint64_t seed) {
  if (scene.media.empty()) return {};
  if (!scene.mill) throw core::InputError("media need a mill to be filled into");
  const geometry::MillGeometry& g = scene.mill->geometry;
  const double R = g.radius_m(), L = g.length_m, mill_volume = core::pi * R * R * L;
  const bool periodic = g.periodic_axial;
  std::vector<Particle> out;
  for (const MediaClass& c : scene.media) {
    const double r = c.diameter_m / 2, v = 4.0 / 3.0 * core::pi * r * r * r;
    const int count = c.count > 0 ? c.count : static_cast<int>(std::llround(c.fill_fraction * mill_volume / v));
    for (int k = 0; k < count; ++k) out.push_back(Particle{r, c.material, core::Vec3::Zero(), core::Vec3::Zero(), core::Vec3::Zero()});
  }
  Rng rng{seed * 0x2545F4914F6CDD1Dull + 12345};
  // Fisher-Yates with the seeded generator: the same on every platform
  for (std::size_t k = out.size(); k > 1; --k) {
    const auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(k));
    std::swap(out[k - 1], out[std::min(j, k - 1)]);
  }
  double r_max = 0;
  for (const Particle& p : out) r_max = std::max(r_max, p.radius_m);
  const geometry::WallQuery wq(g);
  // columns: a grid over (x, z) of cells at least one contact distance wide, each listing the balls whose centre
  // lies in it (at any height)
  const double cell = 2.04 * r_max;
  const int nx = std::max(1, static_cast<int>(std::ceil(2 * R / cell))), nz = std::max(1, static_cast<int>(std::floor(L / cell)));
  const double cell_z = periodic ? L / nz : cell;
  const int nzc = periodic ? nz : std::max(1, static_cast<int>(std::ceil(L / cell)));
  std::vector<std::vector<int>> column(static_cast<std::size_t>(nx) * static_cast<std::size_t>(nzc));
  auto cx_of = [&](double x) { return std::clamp(static_cast<int>(std::floor((x + R) / cell)), 0, nx - 1); };
  auto cz_of = [&](double z) { return std::clamp(static_cast<int>(std::floor(z / cell_z)), 0, nzc - 1); };
  std::vector<Particle> placed;
  placed.reserve(out.size());
  constexpr int deposition_tries = 128;
  for (Particle p : out) {
    const double r = p.radius_m, clear = 0.02 * r, floor_r = R - r - clear;
    bool found = false;
    core::Vec3 best = core::Vec3::Zero();
    for (int tries = 0; !found || tries < deposition_tries; ++tries) {
      if (tries >= 20000)
        throw core::InputError("cannot place " + std::to_string(out.size()) + " balls in the mill without overlap (placed " +
                               std::to_string(placed.size()) + "): the fill is too large for the mill volume");
      const double x = floor_r * (2 * rng.uniform() - 1);
      const double z = periodic ? L * rng.uniform() : r + clear + (L - 2 * (r + clear)) * rng.uniform();
      if (!periodic && z > L - r - clear) continue;  // a lid closer than the ball (a mill thinner than it)
      // resting height: on the floor of the shell, or on top of every ball of the column it would overlap
      double y = -std::sqrt(std::max(0.0, floor_r * floor_r - x * x));
      const int cx = cx_of(x), cz = cz_of(z);
      auto rest_on = [&](int kx, int kz, double shift) {  // the balls of column (kx, kz), shifted by shift in z
        for (int q : column[static_cast<std::size_t>(kx) * nzc + kz]) {
          const Particle& o = placed[q];
          const double ddx = o.position_m.x() - x, ddz = o.position_m.z() + shift - z, rr = o.radius_m + r + clear;
          const double h2 = rr * rr - ddx * ddx - ddz * ddz;
          if (h2 > 0) y = std::max(y, o.position_m.y() + std::sqrt(h2));
        }
      };
      for (int kx = std::max(0, cx - 1); kx <= std::min(nx - 1, cx + 1); ++kx) {
        if (!periodic) {
          for (int kz = std::max(0, cz - 1); kz <= std::min(nzc - 1, cz + 1); ++kz) rest_on(kx, kz, 0);
        } else if (nzc < 3) {
          // fewer than three columns along z: every column, with its images across z = 0 and z = L
          for (int kz = 0; kz < nzc; ++kz)
            for (double shift : {-L, 0.0, L}) rest_on(kx, kz, shift);
        } else {
          for (int dz = -1; dz <= 1; ++dz) {
            const int kz = cz + dz;
            rest_on(kx, (kz + nzc) % nzc, kz < 0 ? -L : (kz >= nzc ? L : 0.0));
          }
        }
      }
      if (found && y >= best.y()) continue;  // not lower than the best spot so far
      // lifters and lids: lift the ball in quarter radii until it is clear of them (above its resting height it
      // overlaps no ball of the column); the shell is cleared by floor_r
      bool ok = false;
      for (; x * x + y * y <= floor_r * floor_r; y += 0.25 * r) {
        geometry::WallContacts wc;
        wq.query(core::Vec3(x, y, z), r + clear, wc);
        bool hit = false;
        for (const geometry::WallContact& c : wc) hit |= c.kind != geometry::WallKind::shell;
        if (!hit) {
          ok = true;
          break;
        }
      }
      if (!ok || (found && y >= best.y())) continue;
      best = core::Vec3(x, y, z);
      found = true;
    }
    p.position_m = best;
    column[static_cast<std::size_t>(cx_of(best.x())) * nzc + cz_of(best.z())].push_back(static_cast<int>(placed.size()));
    placed.push_back(p);
  }
  return placed;
}

}  // namespace liftopt::dem
