#pragma once
#include <vector>

#include "optimizer/pareto.hpp"

/// Acquisition functions of the search (all objectives minimised): exact expected hypervolume improvement and
/// the ParEGO scalarisation with expected improvement.
namespace liftopt::optimizer {

/// Disjoint boxes covering the part of the reference box that no point of a front dominates. Each box's corners
/// are indices into `coordinates[k]` (sorted; entry 0 is -infinity), so the per-coordinate factors of EHVI are
/// computed once per candidate.
struct BoxDecomposition {
  std::size_t objectives = 0;
  std::vector<std::vector<double>> coordinates;
  std::vector<int> lower, upper;  ///< box b, objective k at [b * objectives + k]
  std::size_t boxes() const { return objectives ? lower.size() / objectives : 0; }
};

/// Box decomposition of the non-dominated region: a grid over the first m-1 objectives, each grid cell a column
/// from -infinity up to the lowest last objective of the points dominating the cell's corner (Yang et al. 2019
/// style, (n+1)^(m-1) boxes; meant for m = 2 or 3).
BoxDecomposition non_dominated_boxes(const std::vector<Point>& front, const Point& reference);

/// Exact expected hypervolume improvement of a candidate with independent Gaussian objectives N(mean, sd^2)
/// (Emmerich et al. 2006; Yang et al. 2019): sum over boxes of prod_k (G_k(u_k) - G_k(l_k)) with
/// G(a) = E[(a - Y)^+] = (a - mean) Phi(beta) + sd phi(beta), beta = (a - mean)/sd.
double expected_hypervolume_improvement(const BoxDecomposition& boxes, const std::vector<double>& mean,
                                        const std::vector<double>& sd);

/// Hypervolume improvement of a known point y over the front the boxes were built from.
double hypervolume_improvement(const BoxDecomposition& boxes, const std::vector<double>& y);

/// Expected improvement below `best` of N(mean, sd^2) (minimisation; Jones et al. 1998).
double expected_improvement(double best, double mean, double sd);

/// E[(a - Y)^+] for Y ~ N(mean, sd^2), accurate far in the tail.
double expected_shortfall(double a, double mean, double sd);

/// ParEGO's augmented Chebyshev scalarisation (Knowles 2006) of objectives already scaled to [0, 1]:
/// max_k(w_k f_k) + rho * sum_k w_k f_k.
double augmented_chebyshev(const std::vector<double>& f, const std::vector<double>& weights, double rho = 0.05);

}  // namespace liftopt::optimizer
