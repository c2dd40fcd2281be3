// RowAccumulator (sph/row_accumulator.hpp): the per-row sums of a half-list pass filled
// by several threads equal the serial sums, are the same bits on every run at a thread
// count, and send to the overflow lists exactly the contributions to a later block's row.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <vector>

#include "sph/row_accumulator.hpp"

using thermosph::RowAccumulator;

namespace {

struct Pair {
  int j, k;  // k > j (a half list)
  double value;
};

/// A half list over `rows` rows: each row's partners mostly near it (as a space-filling
/// order leaves them), a few far ahead.
std::vector<Pair> half_list(int rows) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  std::uniform_int_distribution<int> near(1, 12), far(0, 20);
  std::vector<Pair> pairs;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < 6; ++i) {
      const int k = far(gen) == 0 ? j + 1 + static_cast<int>(gen() % rows) : j + near(gen);
      if (k < rows) pairs.push_back({j, k, value(gen)});
    }
  return pairs;
}

/// Row j gets +value, row k gets -2 value in slot 0 and value^2 in slot 1, through the
/// accumulator with `threads` threads, rows split as the passes split them.
std::vector<double> accumulate(const std::vector<Pair>& pairs, int rows, int threads, std::size_t* overflow) {
  std::vector<int> first(rows + 1, 0);  // pairs are in j order: each row's range
  for (const Pair& p : pairs) ++first[p.j + 1];
  for (int j = 0; j < rows; ++j) first[j + 1] += first[j];
  RowAccumulator sums;
  sums.prepare(rows, 2, threads);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const RowAccumulator::Block block = sums.begin_block(t, omp_get_num_threads());
    const auto mine = sums.view<2>(t, block);
    for (int j = block.begin; j < block.end; ++j) {
      double own0 = 0.0, own1 = 0.0;
      for (int i = first[j]; i < first[j + 1]; ++i) {
        own0 += pairs[i].value;
        own1 += 0.5 * pairs[i].value;
        double* out = mine.target(pairs[i].k);
        out[0] -= 2.0 * pairs[i].value;
        out[1] += pairs[i].value * pairs[i].value;
      }
      mine.row(j)[0] += own0;
      mine.row(j)[1] += own1;
    }
  }
  sums.add_overflow();
  if (overflow) *overflow = sums.overflow_count();
  std::vector<double> out(2 * static_cast<std::size_t>(rows));
  for (int j = 0; j < rows; ++j) {
    out[2 * j] = sums.row(j)[0];
    out[2 * j + 1] = sums.row(j)[1];
  }
  return out;
}

}  // namespace

TEST(RowAccumulator, ThreadedSumsEqualTheSerialOnesAndRepeatBitForBit) {
  const int rows = 5000;
  const std::vector<Pair> pairs = half_list(rows);
  std::vector<double> serial(2 * rows, 0.0);
  for (const Pair& p : pairs) {
    serial[2 * p.j] += p.value;
    serial[2 * p.j + 1] += 0.5 * p.value;
    serial[2 * p.k] -= 2.0 * p.value;
    serial[2 * p.k + 1] += p.value * p.value;
  }
  // Crossing pairs: those whose k lies in a later block than j, for 3 threads.
  std::size_t crossing = 0;
  for (const Pair& p : pairs) {
    int bj = 0, bk = 0;
    for (int t = 0; t < 3; ++t) {
      const auto b = RowAccumulator::block_of(rows, t, 3);
      if (p.j >= b.begin && p.j < b.end) bj = t;
      if (p.k >= b.begin && p.k < b.end) bk = t;
    }
    crossing += bk > bj;
  }
  for (int threads : {1, 2, 3}) {
    std::size_t overflow = 0;
    const std::vector<double> a = accumulate(pairs, rows, threads, &overflow);
    const std::vector<double> b = accumulate(pairs, rows, threads, nullptr);
    double worst = 0.0;
    for (int i = 0; i < 2 * rows; ++i) worst = std::max(worst, std::abs(a[i] - serial[i]));
    EXPECT_LT(worst, 1e-12) << threads << " threads";
    EXPECT_EQ(a, b) << threads << " threads: not the same bits twice";
    if (threads == 1) {
      EXPECT_EQ(overflow, 0u);
    } else {
      EXPECT_GT(overflow, 0u);
    }
    if (threads == 3) {
      EXPECT_EQ(overflow, crossing);
    }
  }
}
