// Tests of core/cli/validators.h (header-only), in the unit-test executable.
#include "core/cli/validators.h"

#include <gtest/gtest.h>

#include <cfloat>

#include "core/io/limits.h"

namespace sbmpd::cli {
namespace {

// Parses `value` for an option --x checked by `v`; returns CLI11's message ("" when accepted).
std::string Check(const CLI::Validator& v, const std::string& value) {
  CLI::App app;
  double x = 0;
  app.add_option("--x", x)->check(v);
  try {
    app.parse(std::vector<std::string>{value, "--x"});  // CLI11 takes the arguments reversed
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "";
}

// Regression (issue 12): NaN passed every range check; ranges printed 309 digits of DBL_MAX.
TEST(CliValidators, RejectNanAndInfinityWithShortMessages) {
  EXPECT_EQ(Check(FiniteRange(0.0, 1.0), "nan"), "--x: 'nan' is not a number in [0, 1]");
  EXPECT_EQ(Check(FiniteRange(0.0, 1.0), "0.3"), "");
  EXPECT_EQ(Check(FiniteRange(0.0, 1.0), "1"), "");
  EXPECT_NE(Check(FiniteRange(0.0, 1.0), "1.5"), "");
  EXPECT_NE(Check(FiniteRange(0.0, 1.0), "inf"), "");
  EXPECT_NE(Check(FiniteRange(0.0, 1.0), "0.3x"), "");
  EXPECT_EQ(Check(FinitePositive, "-nan"), "--x: '-nan' is not a finite number > 0");
  EXPECT_NE(Check(FinitePositive, "0"), "");
  EXPECT_NE(Check(FinitePositive, "1e309"), "");
  EXPECT_EQ(Check(FinitePositive, "1e300"), "");
  EXPECT_EQ(Check(FiniteNonNegative, "0"), "");
  EXPECT_NE(Check(FiniteNonNegative, "-1e-300"), "");
  EXPECT_EQ(Check(FiniteRangeOr(0, 1e6, -1), "-1"), "");
  EXPECT_NE(Check(FiniteRangeOr(0, 1e6, -1), "-0.5"), "");
  const std::string big = Check(FiniteRange(0, DBL_MAX), "nan");
  EXPECT_LT(big.size(), 60u) << big;
  EXPECT_EQ(Check(IntegerRange(0, kMaxTemporalWindowM), "1001"), "--x: '1001' is not an integer in [0, 1000]");
  EXPECT_EQ(Check(IntegerRange(0, kMaxTemporalWindowM), "12"), "");
  EXPECT_NE(Check(IntegerRange(0, 10), "99999999999999999999"), "");
  const std::string junk = Check(FinitePositive, std::string("1\n\x1b[2J") + std::string(500, '9'));
  EXPECT_EQ(junk.find('\n'), std::string::npos);
  EXPECT_LT(junk.size(), 120u) << junk;
}

}  // namespace
}  // namespace sbmpd::cli
