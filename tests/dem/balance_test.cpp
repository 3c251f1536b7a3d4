// The split of the kernel's fixed blocks among the threads (dem/balance.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <vector>

#include "dem/balance.hpp"

namespace liftopt::dem {
namespace {

double largest_load(const std::vector<double>& work, const std::vector<int>& bound) {
  double m = 0;
  for (std::size_t t = 0; t + 1 < bound.size(); ++t) {
    double s = 0;
    for (int q = bound[t]; q < bound[t + 1]; ++q) s += work[q];
    m = std::max(m, s);
  }
  return m;
}

// The least largest load over every contiguous split that gives each thread at least one block, by trying them all.
double brute_force_best(const std::vector<double>& work, int threads) {
  const int n = static_cast<int>(work.size());
  double best = 1e300;
  std::vector<int> bound(threads + 1, n);
  bound[0] = 0;
  std::function<void(int, int)> place = [&](int t, int from) {
    if (t == threads) {
      best = std::min(best, largest_load(work, bound));
      return;
    }
    for (int p = from + 1; p <= n - (threads - t); ++p) {
      bound[t] = p;
      place(t + 1, p);
    }
  };
  place(1, 0);
  return best;
}

// Blocks of equal pair counts but of unequal measured work (the toe of the charge, where the contacts and the
// walls are, in the first blocks): the count split gives each thread 4 blocks and thread 0 three quarters of
// the work; the measured split moves a block to the lighter thread and cuts the busiest thread's work from 12
// to 9.
TEST(BalanceBlocks, MovesWorkToTheLighterThread) {
  const std::vector<double> counts(8, 1.0), measured{3, 3, 3, 3, 1, 1, 1, 1};
  EXPECT_EQ(balance_blocks(counts, 2), (std::vector<int>{0, 4, 8}));
  const std::vector<int> b = balance_blocks(measured, 2);
  EXPECT_EQ(b, (std::vector<int>{0, 3, 8}));
  EXPECT_EQ(largest_load(measured, b), 9);
  EXPECT_EQ(largest_load(measured, {0, 4, 8}), 12);
}

// Over random work, 1 to 12 blocks and 1 to 4 threads: boundaries from 0 to the block count, never backwards,
// each thread at least one block, the busiest thread's work the least any contiguous split gives, and the same
// split for the same work.
TEST(BalanceBlocks, IsTheBestContiguousSplit) {
  std::uint64_t s = 12345;
  auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 12, threads = 1 + (trial / 12) % 4;
    if (threads > n) continue;
    std::vector<double> work(n);
    for (double& w : work) w = uniform() < 0.2 ? 10 * uniform() : uniform();
    const std::vector<int> b = balance_blocks(work, threads);
    ASSERT_EQ(static_cast<int>(b.size()), threads + 1);
    EXPECT_EQ(b.front(), 0);
    EXPECT_EQ(b.back(), n);
    for (int t = 0; t < threads; ++t) EXPECT_LT(b[t], b[t + 1]) << "trial " << trial << " thread " << t;
    EXPECT_DOUBLE_EQ(largest_load(work, b), brute_force_best(work, threads)) << "trial " << trial;
    EXPECT_EQ(balance_blocks(work, threads), b);
  }
}

// One heavy block: it gets a thread of its own, and the others share the rest.
TEST(BalanceBlocks, AHeavyBlockGetsAThreadOfItsOwn) {
  const std::vector<double> work{1, 1, 20, 1, 1, 1};
  const std::vector<int> b = balance_blocks(work, 3);
  EXPECT_EQ(b, (std::vector<int>{0, 2, 3, 6}));
}

// The cuts of split_by_running_sum over a work vector, all threads + 1 of them.
std::vector<int> running_sum_cuts(const std::vector<std::int64_t>& work, int threads) {
  std::vector<std::int64_t> run(work.size());
  std::int64_t sum = 0;
  for (std::size_t i = 0; i < work.size(); ++i) run[i] = sum += work[i];
  std::vector<int> cut(threads + 1);
  for (int u = 0; u <= threads; ++u) cut[u] = split_by_running_sum(static_cast<int>(work.size()), threads, u, [&](int i) { return run[i]; });
  return cut;
}

std::int64_t run_work(const std::vector<std::int64_t>& work, int from, int to) {
  std::int64_t s = 0;
  for (int i = from; i < to; ++i) s += work[i];
  return s;
}

// A periodic slice's pair search, 4 layers of 10 particles: the first layer also searches the last one's rows
// through the wrap (8 a particle), the middle ones their own half and the next (5), the last only its own half
// (2). Split by count, thread 0 gets 130 of 200; by the running sum 100 each, the cut 4 particles into layer 2.
TEST(SplitByRunningSum, GivesEachThreadHalfTheSearchOfAPeriodicSlice) {
  std::vector<std::int64_t> work;
  for (std::int64_t w : {8, 5, 5, 2}) work.insert(work.end(), 10, w);
  EXPECT_EQ(run_work(work, 0, 20), 130);
  const std::vector<int> cut = running_sum_cuts(work, 2);
  EXPECT_EQ(cut, (std::vector<int>{0, 14, 40}));
  EXPECT_EQ(run_work(work, 0, 14), 100);
}

// Over random whole-number work (zeros and heavy items among it), 1 to 300 items and 1 to 5 threads: cuts from 0
// to the item count, never backwards, each thread's work within one item's work of the total / threads, on 2
// threads the least largest load of any cut, and the same cuts for the same work.
TEST(SplitByRunningSum, CutsNearTheEvenShares) {
  std::uint64_t s = 987654321;
  auto next = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return s >> 33;
  };
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(next() % 300), threads = 1 + trial % 5;
    std::vector<std::int64_t> work(n);
    for (std::int64_t& w : work) {
      const std::uint64_t r = next() % 10;
      w = r == 0 ? 0 : r == 1 ? static_cast<std::int64_t>(next() % 1000) : static_cast<std::int64_t>(next() % 50);
    }
    const std::int64_t total = run_work(work, 0, n), heaviest = *std::max_element(work.begin(), work.end());
    const std::vector<int> cut = running_sum_cuts(work, threads);
    EXPECT_EQ(cut.front(), 0);
    EXPECT_EQ(cut.back(), n);
    for (int t = 0; t < threads; ++t) {
      ASSERT_LE(cut[t], cut[t + 1]) << "trial " << trial << " thread " << t;
      const std::int64_t w = run_work(work, cut[t], cut[t + 1]);
      EXPECT_LE(std::abs(w * threads - total), heaviest * threads) << "trial " << trial << " thread " << t;
    }
    if (threads == 2) {
      std::int64_t best = total;
      for (int p = 0; p <= n; ++p) best = std::min(best, std::max(run_work(work, 0, p), run_work(work, p, n)));
      EXPECT_EQ(std::max(run_work(work, 0, cut[1]), run_work(work, cut[1], n)), best) << "trial " << trial;
    }
    EXPECT_EQ(running_sum_cuts(work, threads), cut);
  }
}

}  // namespace
}  // namespace liftopt::dem
