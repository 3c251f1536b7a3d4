#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "optimizer/pareto.hpp"

namespace opt = liftopt::optimizer;

namespace {

// Brute force: the grid spanned by every coordinate; a cell counts when some point is <= its lower corner.
double brute_force_hypervolume(const std::vector<opt::Point>& pts, const opt::Point& ref) {
  const std::size_t d = ref.size();
  std::vector<std::vector<double>> grid(d);
  for (std::size_t k = 0; k < d; ++k) {
    for (const auto& p : pts) grid[k].push_back(std::min(p[k], ref[k]));
    grid[k].push_back(ref[k]);
    std::sort(grid[k].begin(), grid[k].end());
    grid[k].erase(std::unique(grid[k].begin(), grid[k].end()), grid[k].end());
  }
  std::vector<std::size_t> idx(d, 0);
  double total = 0;
  for (;;) {
    double vol = 1;
    bool ok = true;
    for (std::size_t k = 0; k < d && ok; ++k) {
      if (idx[k] + 1 >= grid[k].size()) ok = false;
      else vol *= grid[k][idx[k] + 1] - grid[k][idx[k]];
    }
    if (ok) {
      bool covered = false;
      for (const auto& p : pts) {
        bool c = true;
        for (std::size_t k = 0; k < d && c; ++k) c = p[k] <= grid[k][idx[k]];
        covered = covered || c;
      }
      if (covered) total += vol;
    }
    std::size_t k = 0;
    while (k < d && ++idx[k] + 1 >= grid[k].size()) idx[k++] = 0;
    if (k == d) break;
  }
  return total;
}

std::vector<opt::Point> random_points(std::size_t n, std::size_t d, std::mt19937_64& rng, bool on_sphere) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<opt::Point> pts(n, opt::Point(d));
  for (auto& p : pts) {
    double norm = 0;
    for (auto& x : p) {
      x = on_sphere ? std::abs(g(rng)) : u(rng);
      norm += x * x;
    }
    if (on_sphere)
      for (auto& x : p) x /= std::sqrt(norm);  // mutually non-dominated: a realistic front
  }
  return pts;
}

}  // namespace

TEST(Hypervolume, HandComputedCases) {
  // one point (0.5, 0.5) against (1, 1): a 0.5 x 0.5 square
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0.5, 0.5}}, {1, 1}), 0.25);
  // staircase (0,2),(1,1),(2,0) against (3,3): 3x1 + 2x1 + 1x1 = 6
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0, 2}, {1, 1}, {2, 0}}, {3, 3}), 6.0);
  // a dominated point and a point outside the box change nothing
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0, 2}, {1, 1}, {2, 0}, {2, 2}, {4, -1}}, {3, 3}), 6.0);
  // 3D: unit-corner cube (0,0,0) against (1,2,3) is 6; adding (0.5,0.5,0.5) inside it changes nothing
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0, 0, 0}, {0.5, 0.5, 0.5}}, {1, 2, 3}), 6.0);
  // 3D: two boxes (0,1,0) and (1,0,0) against (2,2,1): union = 2*1*1 + 2*1*1 - 1*1*1 = 3
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0, 1, 0}, {1, 0, 0}}, {2, 2, 1}), 3.0);
  // 4D: (0.5,...) against (1,...): 0.5^4
  EXPECT_DOUBLE_EQ(opt::hypervolume({{0.5, 0.5, 0.5, 0.5}}, {1, 1, 1, 1}), 0.0625);
  EXPECT_DOUBLE_EQ(opt::hypervolume({}, {1, 1}), 0.0);
}

TEST(Hypervolume, RandomFrontsMatchBruteForce) {
  std::mt19937_64 rng(42);
  for (std::size_t d : {2u, 3u, 4u}) {
    for (int trial = 0; trial < 20; ++trial) {
      const bool sphere = trial % 2 == 0;
      const std::size_t n = d == 4 ? 7 : 12;
      auto pts = random_points(n, d, rng, sphere);
      const opt::Point ref(d, 1.05);
      const double exact = opt::hypervolume(pts, ref);
      EXPECT_NEAR(exact, brute_force_hypervolume(pts, ref), 1e-12) << "d=" << d << " trial " << trial;
    }
  }
}

TEST(Pareto, RanksMatchBruteForcePeeling) {
  std::mt19937_64 rng(3);
  for (std::size_t d : {2u, 3u}) {
    auto pts = random_points(60, d, rng, false);
    pts.push_back(pts[5]);  // an exact duplicate shares its twin's rank
    const auto ranks = opt::non_dominated_ranks(pts);
    // brute force: repeatedly remove the points nobody remaining dominates
    std::vector<int> expect(pts.size(), -1);
    for (int r = 0;; ++r) {
      std::vector<std::size_t> layer;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        if (expect[i] >= 0) continue;
        bool dominated = false;
        for (std::size_t j = 0; j < pts.size(); ++j)
          if (expect[j] < 0 && opt::dominates(pts[j], pts[i])) dominated = true;
        if (!dominated) layer.push_back(i);
      }
      if (layer.empty()) break;
      for (auto i : layer) expect[i] = r;
    }
    EXPECT_EQ(ranks, expect);
    std::vector<std::size_t> front;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (expect[i] == 0) front.push_back(i);
    EXPECT_EQ(opt::pareto_front(pts), front);
  }
}

TEST(Pareto, Dominance) {
  EXPECT_TRUE(opt::dominates({1, 2}, {1, 3}));
  EXPECT_FALSE(opt::dominates({1, 2}, {1, 2}));
  EXPECT_FALSE(opt::dominates({1, 3}, {2, 2}));
}
