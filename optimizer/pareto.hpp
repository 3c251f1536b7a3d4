#pragma once
#include <vector>

/// Pareto dominance, non-dominated sorting and exact hypervolume. Every objective is minimised.
namespace liftopt::optimizer {

using Point = std::vector<double>;

/// True when `a` is no worse than `b` in every objective and better in at least one (minimisation).
bool dominates(const Point& a, const Point& b);

/// Non-domination rank of every point (0 = the Pareto front), by Deb et al.'s fast non-dominated sort.
std::vector<int> non_dominated_ranks(const std::vector<Point>& points);

/// Indices of the non-dominated points (duplicates of a front point are all kept).
std::vector<std::size_t> pareto_front(const std::vector<Point>& points);

/// Exact hypervolume dominated by `points` and bounded by `reference` (points not strictly better than the
/// reference in every objective contribute nothing). 2D: sort and sweep; 3D and more: slicing along the last
/// objective (HSO, While et al. 2006) down to the 2D sweep, on the non-dominated points of each slice.
double hypervolume(const std::vector<Point>& points, const Point& reference);

}  // namespace liftopt::optimizer
