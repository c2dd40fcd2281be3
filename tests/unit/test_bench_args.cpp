// The benchmark programs' command-line numbers (bench/bench_args.hpp): whole numbers in
// range are taken, anything else is refused with the option's name.
#include <gtest/gtest.h>

#include <string>

#include "bench/bench_args.hpp"

namespace thermosph::bench {
namespace {

std::string refusal(const auto& call) {
  try {
    call();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(BenchArgs, WholeNumbersInRangeAreTaken) {
  EXPECT_EQ(integer_argument("--steps", "200", 1), 200);
  EXPECT_EQ(integer_argument("--fuse", "0", 0), 0);
  EXPECT_EQ(number_argument("--warm", "2e-7"), 2e-7);
  EXPECT_EQ(number_argument("--warm", "-1.5"), -1.5);
}

TEST(BenchArgs, PartNumbersOutOfRangeAndMissingValuesAreRefusedByName) {
  EXPECT_EQ(refusal([] { integer_argument("--steps", "10x", 1); }), "--steps: expected an integer, got '10x'");
  EXPECT_EQ(refusal([] { integer_argument("--steps", "", 1); }), "--steps: expected an integer, got ''");
  EXPECT_EQ(refusal([] { integer_argument("--steps", "1.5", 1); }), "--steps: expected an integer, got '1.5'");
  EXPECT_EQ(refusal([] { integer_argument("--blocks", "0", 1); }), "--blocks: 0 is out of range [1, ...]");
  EXPECT_EQ(refusal([] { integer_argument("dimension", "4", 2, 3); }), "dimension: 4 is out of range [2, 3]");
  EXPECT_EQ(refusal([] { integer_argument("side", "99999999999999999999", 2); }),
            "side: expected an integer, got '99999999999999999999'");
  EXPECT_EQ(refusal([] { number_argument("--warm", "1e-7s"); }), "--warm: expected a number, got '1e-7s'");
  EXPECT_EQ(refusal([] { number_argument("--warm", "nan"); }), "--warm: expected a number, got 'nan'");
  EXPECT_EQ(refusal([] { number_argument("--warm", "1e999"); }), "--warm: expected a number, got '1e999'");
  char program[] = "p", option[] = "--steps", value[] = "7";
  char* argv[] = {program, option, value, nullptr};
  int i = 1;
  EXPECT_STREQ(option_value(3, argv, i), "7");
  EXPECT_EQ(i, 2);
  i = 1;
  EXPECT_EQ(refusal([&] { option_value(2, argv, i); }), "--steps needs a value");
}

}  // namespace
}  // namespace thermosph::bench
