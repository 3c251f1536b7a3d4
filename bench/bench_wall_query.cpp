// Wall query cost per point: a 250 mm lab mill (R = 0.125 m) with 24 rectangular lifters, random points inside
// the mill, range 12.5 mm (a ball radius plus skin). Straight and helical bars, and the plain shell for scale.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/units.hpp"
#include "geometry/wall_query.hpp"

namespace {

using namespace liftopt;

geometry::MillGeometry lab_mill(double pitch_m, int count) {
  geometry::MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.1;
  m.lifter_rows[0].count = count;
  m.lifter_rows[0].profile = geometry::Rectangular{0.012, 0.012};
  m.lifter_rows[0].helical_pitch_m = pitch_m;
  return m;
}

std::vector<core::Vec3> random_points(int n, double R, double L) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<core::Vec3> pts;
  pts.reserve(n);
  while (static_cast<int>(pts.size()) < n) {
    const double x = R * (2 * u(rng) - 1), y = R * (2 * u(rng) - 1);
    if (x * x + y * y < R * R) pts.emplace_back(x, y, L * u(rng));
  }
  return pts;
}

void run(benchmark::State& state, const geometry::MillGeometry& mill) {
  const geometry::WallQuery q(mill);
  const auto pts = random_points(1 << 16, mill.radius_m(), mill.length_m);
  geometry::WallContacts out;
  std::size_t i = 0;
  long contacts = 0;
  for (auto _ : state) {
    q.query(pts[i], 0.0125, out);
    contacts += out.count;
    benchmark::DoNotOptimize(out);
    i = (i + 1) & (pts.size() - 1);
  }
  state.counters["contacts_per_query"] =
      benchmark::Counter(static_cast<double>(contacts) / static_cast<double>(state.iterations()));
}

void BM_straight_24(benchmark::State& s) { run(s, lab_mill(std::numeric_limits<double>::infinity(), 24)); }
void BM_helical_24(benchmark::State& s) { run(s, lab_mill(0.5, 24)); }
void BM_plain_shell(benchmark::State& s) { run(s, lab_mill(std::numeric_limits<double>::infinity(), 0)); }

}  // namespace

BENCHMARK(BM_straight_24);
BENCHMARK(BM_helical_24);
BENCHMARK(BM_plain_shell);
BENCHMARK_MAIN();
