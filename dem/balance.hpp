#pragma once
// How the DEM kernel shares its fixed blocks of particles out to the threads (dem/engine.hpp: blocks).
#include <cstdint>
#include <cstdlib>
#include <vector>

namespace liftopt::dem {

/// Contiguous runs of blocks for `threads` threads, as threads + 1 boundaries into `work` (the measured work of
/// each block), that make the largest thread's work as small as it can be: every step waits at a barrier for
/// the slowest thread. Each thread gets at least one block while there are as many blocks as threads; of equal
/// splits the one with the earliest boundaries is taken, so the same work always gives the same split. Which
/// thread computes a block changes no result (the sums run within and over blocks in a fixed order), so the
/// work may be a measured time.
std::vector<int> balance_blocks(const std::vector<double>& work, int threads);

/// Boundary u (0 <= u <= threads) of a split of n items into `threads` contiguous runs of about equal work, given
/// the running sums of the items' work (running(i) = work of items 0 .. i, never decreasing, all work >= 0): of
/// the two cuts either side of u / threads of the total, the one whose work before it (running(p - 1)) lies
/// nearer (the earlier on a tie), so the same work always gives the same split. Each run's work is then within one item's work of the total
/// / threads, and on 2 threads the split is the best there is. For the rebuild's pair search, split by particle
/// (thousands of items, where balance_blocks' exact partition would cost too much): each thread can find its own
/// two boundaries, about log2(n) calls of running each.
template <class Running>
int split_by_running_sum(int n, int threads, int u, Running&& running) {
  if (u <= 0 || n <= 0) return 0;
  if (u >= threads) return n;
  const std::int64_t total = running(n - 1);
  // work before cut p, for p in 0 .. n
  auto before = [&](int p) -> std::int64_t { return p == 0 ? 0 : running(p - 1); };
  // u / threads of the total, times threads (so that the comparisons stay in whole numbers)
  const std::int64_t target = total * u;
  // the first cut whose work before it reaches the target: before(hi) * threads >= target
  int lo = 0, hi = n;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (before(mid) * threads >= target) hi = mid;
    else lo = mid + 1;
  }
  if (hi > 0 && target - before(hi - 1) * threads <= before(hi) * threads - target) return hi - 1;
  return hi;
}

}  // namespace liftopt::dem
