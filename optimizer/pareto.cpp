#include "optimizer/pareto.hpp"

#include <algorithm>
#include <cstddef>

namespace liftopt::optimizer {

bool dominates(const Point& a, const Point& b) {
  bool better = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    if (a[k] < b[k]) better = true;
  }
  return better;
}

std::vector<int> non_dominated_ranks(const std::vector<Point>& points) {
  const std::size_t n = points.size();
  std::vector<std::vector<std::size_t>> dominated(n);
  std::vector<int> count(n, 0), rank(n, -1);
  std::vector<std::size_t> current;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      if (dominates(points[i], points[j]))
        dominated[i].push_back(j);
      else if (dominates(points[j], points[i]))
        ++count[i];
    }
    if (count[i] == 0) current.push_back(i);
  }
  for (int r = 0; !current.empty(); ++r) {
    std::vector<std::size_t> next;
    for (auto i : current) {
      rank[i] = r;
      for (auto j : dominated[i])
        if (--count[j] == 0) next.push_back(j);
    }
    current = std::move(next);
  }
  return rank;
}

std::vector<std::size_t> pareto_front(const std::vector<Point>& points) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    bool dominated = false;
    for (std::size_t j = 0; j < points.size() && !dominated; ++j) dominated = j != i && dominates(points[j], points[i]);
    if (!dominated) out.push_back(i);
  }
  return out;
}

namespace {

// Area dominated by 2D points (all strictly inside the reference box).
double sweep_2d(std::vector<Point> p, double r0, double r1) {
  std::sort(p.begin(), p.end(), [](const Point& a, const Point& b) { return a[0] < b[0] || (a[0] == b[0] && a[1] < b[1]); });
  double area = 0, best1 = r1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    best1 = std::min(best1, p[i][1]);
    const double right = i + 1 < p.size() ? p[i + 1][0] : r0;
    area += (right - p[i][0]) * (r1 - best1);
  }
  return area;
}

std::vector<Point> non_dominated(const std::vector<Point>& p) {
  std::vector<Point> out;
  for (auto i : pareto_front(p)) out.push_back(p[i]);
  return out;
}

double slice(std::vector<Point> p, const Point& ref, std::size_t dims) {
  if (p.empty()) return 0;
  if (dims == 1) {
    double m = ref[0];
    for (const auto& x : p) m = std::min(m, x[0]);
    return ref[0] - m;
  }
  if (dims == 2) return sweep_2d(std::move(p), ref[0], ref[1]);
  const std::size_t k = dims - 1;
  std::sort(p.begin(), p.end(), [k](const Point& a, const Point& b) { return a[k] < b[k]; });
  double volume = 0;
  std::vector<Point> below;
  for (std::size_t i = 0; i < p.size(); ++i) {
    Point q(p[i].begin(), p[i].begin() + static_cast<std::ptrdiff_t>(k));
    below.push_back(std::move(q));
    const double top = i + 1 < p.size() ? p[i + 1][k] : ref[k];
    if (top <= p[i][k]) continue;
    below = non_dominated(below);
    volume += (top - p[i][k]) * slice(below, ref, k);
  }
  return volume;
}

}  // namespace

double hypervolume(const std::vector<Point>& points, const Point& reference) {
  std::vector<Point> inside;
  for (const auto& p : points) {
    bool ok = p.size() == reference.size();
    for (std::size_t k = 0; ok && k < p.size(); ++k) ok = p[k] < reference[k];
    if (ok) inside.push_back(p);
  }
  if (inside.empty()) return 0;
  return slice(non_dominated(inside), reference, reference.size());
}

}  // namespace liftopt::optimizer
