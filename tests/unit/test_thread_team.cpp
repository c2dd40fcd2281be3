// The per-step passes' fork-join team (sph/thread_team.hpp): every part runs once, on
// its own thread; blocks cover the rows exactly once; reductions equal the serial ones
// on any team size, and fixed-order sums are the same bits on any; an exception in a
// worker's part reaches the caller and leaves the team usable; a nested run is inline;
// the team follows the thread count; sleeping and spinning workers both take every task
// (thousands in a row, no lost wake-up).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "scoped_threads.hpp"
#include "sph/thread_team.hpp"

using namespace thermosph;

namespace {

using thermosph::testing::ScopedThreads;

}  // namespace

TEST(ThreadTeam, EveryPartRunsOnceOnItsOwnThread) {
  for (int size : {1, 2, 3}) {
    ScopedThreads threads(size);
    ThreadTeam& team = ThreadTeam::get();
    ASSERT_EQ(team.size(), size);
    std::vector<std::thread::id> who(size);
    std::vector<int> times(size, 0), seen_size(size, 0);
    team.run([&](int t, int team_size) {
      who[t] = std::this_thread::get_id();
      ++times[t];
      seen_size[t] = team_size;
    });
    EXPECT_EQ(who[0], std::this_thread::get_id());  // part 0 on the caller
    EXPECT_EQ(std::set<std::thread::id>(who.begin(), who.end()).size(), static_cast<std::size_t>(size));
    for (int t = 0; t < size; ++t) {
      EXPECT_EQ(times[t], 1) << "part " << t;
      EXPECT_EQ(seen_size[t], size);
    }
  }
}

TEST(ThreadTeam, BlocksCoverEveryRowOnceAndReductionsEqualTheSerialOnes) {
  const int n = 10007;  // not a multiple of any team size
  std::vector<double> values(n);
  for (int j = 0; j < n; ++j) values[j] = std::sin(0.37 * j) * (j % 13);
  double serial_min = values[0];
  for (double v : values) serial_min = std::min(serial_min, v);
  for (int size : {1, 2, 3}) {
    ScopedThreads threads(size);
    for (int threshold : {0, n}) {  // on the team, and on the caller alone
      std::vector<int> hits(n, 0);
      parallel_blocks(n, threshold, [&](int begin, int end) {
        for (int j = begin; j < end; ++j) ++hits[j];
      });
      EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), n) << size << " threads, threshold " << threshold;
      const double least = parallel_min(n, threshold, [&](int begin, int end) {
        double m = 1e300;
        for (int j = begin; j < end; ++j) m = std::min(m, values[j]);
        return m;
      });
      EXPECT_EQ(least, serial_min);
      const int count = parallel_reduce<int>(
          n, threshold,
          [&](int begin, int end) {
            int c = 0;
            for (int j = begin; j < end; ++j) c += values[j] > 0.0;
            return c;
          },
          [](int a, int b) { return a + b; });
      EXPECT_EQ(count, std::count_if(values.begin(), values.end(), [](double v) { return v > 0.0; }));
    }
  }
}

TEST(ThreadTeam, FixedOrderSumsAreTheSameBitsOnAnyTeamSizeAndCloseToTheExactSums) {
  // Terms of mixed sign and magnitude, so a different order of addition rounds
  // differently: the sums must not depend on the team size or the threshold (the energy
  // balance is written with them), and must be within rounding of a compensated sum.
  for (const int n : {1, 3, 255, 257, 1024, 10007}) {
    std::vector<double> a(n), b(n);
    for (int j = 0; j < n; ++j) {
      a[j] = std::sin(0.37 * j) * std::pow(10.0, j % 7);
      b[j] = 1.0 / (1.0 + j);
    }
    const auto terms = [&](int j, double* sum) {
      sum[0] += a[j];
      sum[1] += a[j] * b[j];
    };
    ScopedThreads one(1);
    const auto reference = fixed_order_sums<2>(n, n, terms);
    // A compensated (Kahan) sum of each as the exact value.
    for (int k = 0; k < 2; ++k) {
      double sum = 0.0, carry = 0.0, magnitude = 0.0;
      for (int j = 0; j < n; ++j) {
        const double term = k == 0 ? a[j] : a[j] * b[j];
        magnitude += std::abs(term);
        const double y = term - carry, t = sum + y;
        carry = (t - sum) - y;
        sum = t;
      }
      EXPECT_NEAR(reference[k], sum, 1e-14 * magnitude) << "n = " << n << ", sum " << k;
    }
    for (int size : {1, 2, 3}) {
      ScopedThreads threads(size);
      for (int threshold : {0, 1000, n}) {
        const auto sums = fixed_order_sums<2>(n, threshold, terms);
        EXPECT_EQ(sums[0], reference[0]) << "n = " << n << ", " << size << " threads, threshold " << threshold;
        EXPECT_EQ(sums[1], reference[1]) << "n = " << n << ", " << size << " threads, threshold " << threshold;
      }
    }
  }
}

TEST(ThreadTeam, AWorkersExceptionReachesTheCallerAndTheTeamGoesOn) {
  ScopedThreads threads(2);
  ThreadTeam& team = ThreadTeam::get();
  EXPECT_THROW(team.run([](int t, int) {
    if (t == 1) throw std::runtime_error("part 1 failed");
  }),
               std::runtime_error);
  std::atomic<int> parts{0};
  team.run([&](int, int) { ++parts; });
  EXPECT_EQ(parts.load(), 2);
}

TEST(ThreadTeam, ANestedRunIsInline) {
  ScopedThreads threads(2);
  std::atomic<int> inner_parts{0}, inner_size{0};
  ThreadTeam::get().run([&](int, int) {
    ThreadTeam::get().run([&](int, int size) {
      ++inner_parts;
      inner_size = size;
    });
  });
  EXPECT_EQ(inner_parts.load(), 2);  // once per outer part, each a team of one
  EXPECT_EQ(inner_size.load(), 1);
}

TEST(ThreadTeam, SleepingAndSpinningWorkersTakeEveryTask) {
  // The team is rebuilt (and reads its spin limit) when the thread count changes.
  for (const char* spin : {"0", "200"}) {
    setenv("THERMOSPH_TEAM_SPIN", spin, 1);
    {
      ScopedThreads one(1);
      ThreadTeam::get();  // a team of one first, so the next is built with this setting
    }
    ScopedThreads threads(2);
    std::vector<long> sum(2, 0);
    for (int task = 0; task < 5000; ++task) {
      ThreadTeam::get().run([&](int t, int) { sum[t] += task; });
      if (task % 1000 == 999) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // past any spin
    }
    const long expected = 5000L * 4999L / 2;
    EXPECT_EQ(sum[0], expected) << "THERMOSPH_TEAM_SPIN=" << spin;
    EXPECT_EQ(sum[1], expected) << "THERMOSPH_TEAM_SPIN=" << spin;
  }
  unsetenv("THERMOSPH_TEAM_SPIN");
}
