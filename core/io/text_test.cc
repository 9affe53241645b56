#include "core/io/text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace sbmpd {
namespace {

std::string Printf(const char* format, double v, int decimals) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, decimals, v);
  return buf;
}

TEST(Text, AppendFixedIsPrintfsText) {
  // Random costs, exact ties at the last digit (dyadic: 1/32 = 0.03125, 0.0625 + 1/32 ...), values
  // next to ties, huge and tiny values, zero and negatives, NaN and infinities.
  std::vector<double> values{0.0, -0.0, 1.0, 0.03125, 0.09375, 0.15625, 0.28125, 0.00005, 0.99995, 1e300, -1e300,
                             1e-300, 123456789.12345, -2.5, std::nan(""), INFINITY, -INFINITY};
  for (int k = 0; k < 64; ++k) {
    values.push_back(k / 32.0);
    values.push_back(std::nextafter(k / 32.0, 1.0));
    values.push_back(std::nextafter(k / 32.0, -1.0));
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 200000; ++k) values.push_back(u(rng));
  for (int decimals : {0, 1, 4, 6}) {
    for (double v : values) {
      std::string got;
      AppendFixed(got, v, decimals);
      ASSERT_EQ(got, Printf("%.*f", v, decimals)) << "value " << v << ", " << decimals << " decimals";
    }
  }
}

TEST(Text, AppendPaddedIsPrintfsText) {
  for (long long v : {0LL, 7LL, 123456LL, 1234567LL, -42LL, -123456LL, 9223372036854775807LL}) {
    for (int width : {0, 1, 6, 10}) {
      std::string got;
      AppendPadded(got, v, width);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%*lld", width, v);
      EXPECT_EQ(got, buf) << v << " width " << width;
    }
  }
}

}  // namespace
}  // namespace sbmpd
