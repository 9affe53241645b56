// CLI11 validators for numeric options that reject NaN and infinities and print short ranges:
//   --min-confidence: 'nan' is not a number in [0, 1]
// (CLI::Range passes NaN, which fails every comparison, and CLI::NonNegativeNumber prints all
// 309 digits of DBL_MAX). Use with ->check(...) in place of CLI::Range / PositiveNumber /
// NonNegativeNumber.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "core/io/error.h"

namespace sbmpd::cli {

namespace detail {

// "%g" of v: 0, 1, 0.5, 1e+06 - short whatever the magnitude.
inline std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// `text` as a finite double (the whole string, spaces around allowed), or false.
inline bool ParseFinite(const std::string& text, double* v) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s, &end);
  if (end == s) return false;
  while (*end == ' ' || *end == '\t') ++end;
  return *end == '\0' && std::isfinite(*v);
}

// `text` as an integer (decimal, the whole string), or false.
inline bool ParseInteger(const std::string& text, long long* v) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  *v = std::strtoll(s, &end, 10);
  return end != s && *end == '\0' && errno == 0;
}

// The validator: `ok` decides, `what` is the range in words ("a number in [0, 1]").
template <typename Ok>
CLI::Validator NumberValidator(const std::string& what, Ok ok) {
  return CLI::Validator(
      [what, ok](std::string& input) -> std::string {
        double v = 0;
        if (ParseFinite(input, &v) && ok(v)) return "";
        return Quoted(input, 40) + " is not " + what;
      },
      what, "");
}

}  // namespace detail

// A finite number in [lo, hi].
inline CLI::Validator FiniteRange(double lo, double hi) {
  return detail::NumberValidator("a number in [" + detail::Short(lo) + ", " + detail::Short(hi) + "]",
                                 [lo, hi](double v) { return v >= lo && v <= hi; });
}

// A finite number in [lo, hi], or exactly `sentinel` (e.g. -1 = "no limit").
inline CLI::Validator FiniteRangeOr(double lo, double hi, double sentinel) {
  return detail::NumberValidator("a number in [" + detail::Short(lo) + ", " + detail::Short(hi) + "] or " +
                                     detail::Short(sentinel),
                                 [lo, hi, sentinel](double v) { return (v >= lo && v <= hi) || v == sentinel; });
}

// A finite number > 0.
inline const CLI::Validator FinitePositive =
    detail::NumberValidator("a finite number > 0", [](double v) { return v > 0; });

// A finite number >= 0.
inline const CLI::Validator FiniteNonNegative =
    detail::NumberValidator("a finite number >= 0", [](double v) { return v >= 0; });

// An integer in [lo, hi] (no fraction, no exponent: "1e3" is refused, as CLI11 would refuse it
// for an integer option anyway).
inline CLI::Validator IntegerRange(long long lo, long long hi) {
  const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [what, lo, hi](std::string& input) -> std::string {
        long long v = 0;
        if (detail::ParseInteger(input, &v) && v >= lo && v <= hi) return "";
        return Quoted(input, 40) + " is not " + what;
      },
      what, "");
}

}  // namespace sbmpd::cli
