// Row-local steps and their fusion into sweeps (sph/step.hpp): a fused plan must leave
// every row and every finish exactly as the unfused plan does, on any team size and
// chunk, each part seeing its chunk's rows already through the parts before it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "scoped_threads.hpp"
#include "sph/step.hpp"

namespace thermosph {
namespace {

using testing::ScopedThreads;

// A toy state: two row fields, a scalar the steps' sweeps read (changed only by the
// step that is not row-local: a finish may not change what a later part's sweep reads),
// and a log of the finishes.
struct Toy {
  std::vector<double> x, y;
  double scale = 1.0;
  std::vector<std::string> log;
};

constexpr double inf = std::numeric_limits<double>::infinity();

// x_j <- x_j + scale (scale as prepared); least: min x_j, logged by the finish.
Step<Toy> add_scale() {
  return row_step<Toy>(
      "add", {}, {},
      [](Toy& s) {
        double* x = s.x.data();
        const double scale = s.scale;
        return RowSweep{static_cast<int>(s.x.size()), 0, [=](int begin, int end) {
                          double least = inf;
                          for (int j = begin; j < end; ++j) least = std::min(least, x[j] += scale);
                          return least;
                        }};
      },
      [](Toy& s, double least) { s.log.push_back("add " + std::to_string(least)); });
}

// y_j <- x_j^2 - y_j (reads the row x as the step before left it); least: the first row
// whose y is negative (its index; the row count if none). No finish of its own but a log.
Step<Toy> square_minus() {
  return row_step<Toy>(
      "square", {}, {},
      [](Toy& s) {
        const double* x = s.x.data();
        double* y = s.y.data();
        const int n = static_cast<int>(s.x.size());
        return RowSweep{n, 0, [=](int begin, int end) {
                          double first_negative = n;
                          for (int j = begin; j < end; ++j) {
                            y[j] = x[j] * x[j] - y[j];
                            if (y[j] < 0.0 && j < first_negative) first_negative = j;
                          }
                          return first_negative;
                        }};
      },
      [](Toy& s, double least) { s.log.push_back("square " + std::to_string(least)); });
}

// Not row-local: each row takes its right neighbour's y (a step that must stay on its
// own), and the scale doubles.
Step<Toy> shift() {
  Step<Toy> step{"shift", {}, {}, [](Toy& s) {
                   for (std::size_t j = 0; j + 1 < s.y.size(); ++j) s.y[j] = s.y[j + 1];
                   s.scale *= 2.0;
                   s.log.push_back("shift");
                 }};
  return step;
}

// y_j <- x_{j+1} - x_{j-1} (the ends: 0): reads x from its neighbours' rows (declared).
Step<Toy> difference() {
  return row_step<Toy>("difference", {}, {},
                       [](Toy& s) {
                         const double* x = s.x.data();
                         double* y = s.y.data();
                         const int n = static_cast<int>(s.x.size());
                         return RowSweep{n, 0, [=](int begin, int end) {
                                           for (int j = begin; j < end; ++j)
                                             y[j] = j > 0 && j + 1 < n ? x[j + 1] - x[j - 1] : 0.0;
                                           return inf;
                                         }};
                       },
                       nullptr, {Field::Position});
}

// The toy's x as Field::Position for neighbour_reads (the other steps declare their writes).
Step<Toy> writing_x(Step<Toy> step) {
  step.writes = {Field::Position};
  return step;
}

Toy make_toy(int n) {
  Toy t;
  for (int j = 0; j < n; ++j) {
    t.x.push_back(std::sin(0.37 * j) * 3.0);
    t.y.push_back(std::cos(0.11 * j) * 5.0);
  }
  return t;
}

std::vector<Step<Toy>> toy_plan() {
  return {add_scale(), square_minus(), add_scale(), shift(), add_scale(), square_minus()};
}

void run(std::vector<Step<Toy>>& plan, Toy& t, int steps) {
  for (int i = 0; i < steps; ++i)
    for (auto& s : plan) s.run(t);
}

TEST(RowSteps, FusedSweepsLeaveEveryRowAndFinishAsTheUnfusedPlan) {
  for (int threads : {1, 2, 3}) {
    ScopedThreads scoped(threads);
    for (int n : {0, 1, 5, 255, 256, 257, 1000, 10007}) {
      for (int chunk : {1, 7, 256, 100000}) {
        Toy plain = make_toy(n), fused = make_toy(n);
        auto plain_plan = toy_plan();
        auto fused_plan = fuse_row_steps(toy_plan(), chunk);
        ASSERT_EQ(fused_plan.size(), 3u);  // add | square | add, shift, add | square
        run(plain_plan, plain, 3);
        run(fused_plan, fused, 3);
        SCOPED_TRACE("threads " + std::to_string(threads) + ", n " + std::to_string(n) + ", chunk " +
                     std::to_string(chunk));
        ASSERT_EQ(plain.log, fused.log);
        EXPECT_EQ(plain.scale, fused.scale);
        for (int j = 0; j < n; ++j) {
          ASSERT_EQ(plain.x[j], fused.x[j]) << j;
          ASSERT_EQ(plain.y[j], fused.y[j]) << j;
        }
      }
    }
  }
}

TEST(RowSteps, OnlyConsecutiveRowStepsAreFusedAndTheFusedStepNamesItsParts) {
  auto plan = fuse_row_steps(toy_plan());
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_EQ(plan[0].name, "one sweep of the rows: add | square | add");
  EXPECT_EQ(plan[1].name, "shift");
  EXPECT_FALSE(plan[1].sweep);
  EXPECT_EQ(plan[2].name, "one sweep of the rows: add | square");
  const std::string described = describe_plan(plan);
  EXPECT_NE(described.find("1. one sweep of the rows, chunk by chunk (row-local steps fused):\n     a. add"),
            std::string::npos)
      << described;
  EXPECT_NE(described.find("     c. add"), std::string::npos) << described;
  EXPECT_NE(described.find("2. shift"), std::string::npos) << described;
  // A lone row step stays as it was (its own run, its own sweep).
  std::vector<Step<Toy>> lone{shift(), add_scale(), shift()};
  auto same = fuse_row_steps(std::move(lone));
  ASSERT_EQ(same.size(), 3u);
  EXPECT_EQ(same[1].name, "add");
  EXPECT_TRUE(same[1].sweep);
  // Nine in a row: eight in one sweep, the ninth on its own.
  std::vector<Step<Toy>> nine(9, add_scale());
  auto split = fuse_row_steps(std::move(nine));
  ASSERT_EQ(split.size(), 2u);
  EXPECT_EQ(split[1].name, "add");
}

// A step that reads x from its neighbours sweeps with steps that leave x alone, never
// with one that writes it (before it or after it): the rows ahead of a chunk would not
// yet have moved, those behind it would have moved twice.
TEST(RowSteps, AStepReadingItsNeighboursIsNotSweptWithOneWritingWhatItReads) {
  const auto plan = [] {
    return std::vector<Step<Toy>>{writing_x(add_scale()), difference(), square_minus(), writing_x(add_scale())};
  };
  auto fused = fuse_row_steps(plan(), 16);
  ASSERT_EQ(fused.size(), 3u);
  EXPECT_EQ(fused[0].name, "add");
  EXPECT_EQ(fused[1].name, "one sweep of the rows: difference | square");
  EXPECT_EQ(fused[2].name, "add");
  // The rows themselves, had the four been one sweep: the chunk's neighbours ahead not yet
  // moved by the first add (the differences at chunk ends wrong).
  auto all_in_one = plan();
  std::vector<Step<Toy>> one{detail::fused_row_step(std::move(all_in_one), 16)};
  {
    Toy a = make_toy(1000), b = make_toy(1000);
    auto plain = plan();
    run(plain, a, 1);
    run(one, b, 1);
    EXPECT_NE(a.y, b.y);
  }
  ScopedThreads scoped(2);
  Toy a = make_toy(3001), b = make_toy(3001);
  auto plain = plan();
  run(plain, a, 2);
  run(fused, b, 2);
  for (int j = 0; j < 3001; ++j) {
    ASSERT_EQ(a.x[j], b.x[j]) << j;
    ASSERT_EQ(a.y[j], b.y[j]) << j;
  }
}

TEST(RowSteps, AFinishThatThrowsStopsTheFusedStepAfterTheSweep) {
  ScopedThreads scoped(2);
  Toy t = make_toy(3000);
  t.y.assign(3000, 1e9);  // x^2 - y < 0 on every row: row 0 is the first
  std::vector<Step<Toy>> plan{add_scale(), square_minus()};
  plan[1].finish = [](Toy&, double least) {
    if (least < 3000) throw std::runtime_error("row " + std::to_string(static_cast<int>(least)));
  };
  auto fused = fuse_row_steps(std::move(plan), 64);
  try {
    fused[0].run(t);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "row 0");
  }
  const double least_x = *std::min_element(t.x.begin(), t.x.end());
  EXPECT_EQ(t.log, std::vector<std::string>{"add " + std::to_string(least_x)});  // the first finish ran
  for (int j = 0; j < 3000; ++j) ASSERT_LT(t.y[j], 0.0);                         // every row swept before the finishes
}

TEST(RowSteps, PartsOfDifferentRowCountsAreRefused) {
  std::vector<Step<Toy>> plan{add_scale(), square_minus()};
  plan[1].sweep = [](Toy& s) { return RowSweep{static_cast<int>(s.x.size()) + 1, 0, [](int, int) { return inf; }}; };
  auto fused = fuse_row_steps(std::move(plan));
  Toy t = make_toy(10);
  EXPECT_THROW(fused[0].run(t), std::logic_error);
}

}  // namespace
}  // namespace thermosph
