// Overflow-checked integer arithmetic and safe double -> integer conversion for counts read from
// files (frame counts, shapes, offsets): signed overflow is undefined behaviour in C++, and a
// double outside int64's range (or NaN) converts to garbage, so every such step goes through here.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

namespace sbmpd {

// a + b, a * b; nullopt on int64 overflow.
inline std::optional<int64_t> CheckedAdd(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
  return r;
}
inline std::optional<int64_t> CheckedMul(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

// `v` as an int64 when it is finite, integral and within [lo, hi]; nullopt otherwise.
inline std::optional<int64_t> ExactInteger(double v, int64_t lo, int64_t hi) {
  if (!std::isfinite(v) || v != std::floor(v)) return std::nullopt;
  if (v >= 0x1p63 || v < -0x1p63) return std::nullopt;
  const auto r = static_cast<int64_t>(v);
  if (r < lo || r > hi) return std::nullopt;
  return r;
}

// floor(v) or ceil(v) clamped to [lo, hi] (NaN -> nullopt): a duration converted to frames
// saturates ("at least 1e300 s" is more frames than any clip has) instead of wrapping.
inline std::optional<int64_t> SaturatingFloor(double v, int64_t lo, int64_t hi) {
  if (std::isnan(v)) return std::nullopt;
  const double f = std::floor(v);
  if (f <= static_cast<double>(lo)) return lo;
  if (f >= static_cast<double>(hi)) return hi;
  return static_cast<int64_t>(f);
}
inline std::optional<int64_t> SaturatingCeil(double v, int64_t lo, int64_t hi) {
  if (std::isnan(v)) return std::nullopt;
  const double c = std::ceil(v);
  if (c <= static_cast<double>(lo)) return lo;
  if (c >= static_cast<double>(hi)) return hi;
  return static_cast<int64_t>(c);
}

}  // namespace sbmpd
