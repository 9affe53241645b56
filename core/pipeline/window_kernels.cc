#include "core/pipeline/window_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace sbmpd::stream {

// h[j] = min over d = -M..M of x[j + d], taken in d order from +inf as h = y < h ? y : h (NaN never
// compares smaller, so h is never NaN): LocalMinima's row minima. Small M unrolled (the row read
// once), larger M one pass per offset; clones per instruction set, as the distance kernel.
template <int kM>
__attribute__((always_inline)) inline void MinShiftsFixed(double* __restrict h, const double* __restrict x, int64_t n) {
  for (int64_t j = 0; j < n; ++j) {
    double v = std::numeric_limits<double>::infinity();
    for (int d = -kM; d <= kM; ++d) {
      const double y = x[j + d];
      v = y < v ? y : v;
    }
    h[j] = v;
  }
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void MinShifts(double* __restrict h, const double* __restrict x, int M, int64_t n) {
  switch (M) {
    case 1: return MinShiftsFixed<1>(h, x, n);
    case 2: return MinShiftsFixed<2>(h, x, n);
    case 3: return MinShiftsFixed<3>(h, x, n);
    case 4: return MinShiftsFixed<4>(h, x, n);
    case 5: return MinShiftsFixed<5>(h, x, n);
    default:
      for (int64_t j = 0; j < n; ++j) h[j] = std::numeric_limits<double>::infinity();
      for (int d = -M; d <= M; ++d)
        for (int64_t j = 0; j < n; ++j) h[j] = x[j + d] < h[j] ? x[j + d] : h[j];
  }
}

// h[j - c0], j in [c0, c1): MinShifts over the offsets d with 0 <= j + d < cols (a row `x` of the
// block, indexed by the block's column): the interior at once, the columns near the block's edges
// one by one, in the same d order.
void RowWindowMin(double* h, const double* x, int64_t c0, int64_t c1, int64_t cols, int M) {
  const int64_t lo = std::min(c1, std::max<int64_t>(c0, M)), hi = std::max(lo, std::min(c1, cols - M));
  auto edge = [&](int64_t j) {
    double v = std::numeric_limits<double>::infinity();
    for (int64_t d = -M; d <= M; ++d) {
      if (j + d < 0 || j + d >= cols) continue;
      const double y = x[j + d];
      v = y < v ? y : v;
    }
    h[j - c0] = v;
  };
  for (int64_t j = c0; j < lo; ++j) edge(j);
  if (lo < hi) MinShifts(h + (lo - c0), x + lo, M, hi - lo);
  for (int64_t j = hi; j < c1; ++j) edge(j);
}

// *max = max(*max, the finite values of v) and *nans += their NaNs (*max >= 0). On the bits: a
// non-negative finite double orders as its bit pattern does as an integer, and negative values
// (sign bit set) never exceed *max, so the integer maximum of the bits of the non-negative finite
// values is the maximum, exactly; integer reductions vectorise (floating ones would not, in order).
__attribute__((target_clones("avx512f", "avx2", "default")))
void FiniteMaxAndNans(const double* __restrict v, int64_t n, double* max, int64_t* nans) {
  constexpr int64_t kInfBits = 0x7ff0000000000000, kAbs = 0x7fffffffffffffff;
  int64_t best = 0, nan = 0;
  std::memcpy(&best, max, sizeof best);
  for (int64_t j = 0; j < n; ++j) {
    int64_t b;
    std::memcpy(&b, v + j, sizeof b);
    nan += (b & kAbs) > kInfBits;
    const int64_t f = (b >= 0 && b < kInfBits) ? b : 0;
    best = f > best ? f : best;
  }
  std::memcpy(max, &best, sizeof best);
  *nans += nan;
}

// mask[j] = 1 where v[j] is finite and not below by more than tau the minimum over the rows' h of
// its neighbourhood (`h[0..rows)`: the column minima of the rows a0..a1 around it, in row order):
// LocalMinima's window test relaxed by tau, so only a cell that may be a window minimum at some
// plateau tolerance up to tau passes (the minimum is taken as the scalar test takes it; h is never
// NaN). Branch-free, so it vectorises; the few cells it lets through are tested one by one.
template <int kRows>
__attribute__((always_inline)) inline void WindowMaskFixed(uint8_t* __restrict mask, const double* __restrict v,
                                                          const double* const* h, double tau, int64_t n) {
  const double* __restrict r[kRows];
  for (int k = 0; k < kRows; ++k) r[k] = h[k];
  for (int64_t j = 0; j < n; ++j) {
    double w = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kRows; ++k) {
      const double x = r[k][j];
      w = x < w ? x : w;
    }
    mask[j] = static_cast<uint8_t>(!(w < v[j] - tau) & (std::abs(v[j]) <= std::numeric_limits<double>::max()));
  }
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void WindowMask(uint8_t* __restrict mask, const double* __restrict v, const double* const* h, int rows, double tau,
                int64_t n) {
  switch (rows) {
    case 1: return WindowMaskFixed<1>(mask, v, h, tau, n);
    case 2: return WindowMaskFixed<2>(mask, v, h, tau, n);
    case 3: return WindowMaskFixed<3>(mask, v, h, tau, n);
    case 4: return WindowMaskFixed<4>(mask, v, h, tau, n);
    case 5: return WindowMaskFixed<5>(mask, v, h, tau, n);
    default:
      for (int64_t j = 0; j < n; ++j) {
        double w = std::numeric_limits<double>::infinity();
        for (int k = 0; k < rows; ++k) w = h[k][j] < w ? h[k][j] : w;
        mask[j] = static_cast<uint8_t>(!(w < v[j] - tau) & (std::abs(v[j]) <= std::numeric_limits<double>::max()));
      }
  }
}

// The columns (0-based in the row) that WindowMask lets through, ascending, into `cand`; returns
// their number. The mask is read eight bytes at a time: most words are zero (minima are rare).
int64_t RowCandidates(const double* v, const double* const* h, int rows, double tau, int64_t n,
                      std::vector<uint8_t>& mask, std::vector<int32_t>& cand) {
  const int64_t padded = (n + 7) / 8 * 8;
  if (static_cast<int64_t>(mask.size()) < padded) mask.resize(static_cast<size_t>(padded));
  if (static_cast<int64_t>(cand.size()) < n) cand.resize(static_cast<size_t>(n));
  WindowMask(mask.data(), v, h, rows, tau, n);
  std::fill(mask.begin() + n, mask.begin() + padded, uint8_t{0});
  int64_t found = 0;
  for (int64_t w = 0; w < padded; w += 8) {
    uint64_t bits;
    std::memcpy(&bits, mask.data() + w, 8);
    while (bits) {
      const int byte = __builtin_ctzll(bits) / 8;
      cand[static_cast<size_t>(found++)] = static_cast<int32_t>(w + byte);
      bits &= ~(uint64_t{0xff} << (8 * byte));
    }
  }
  return found;
}

}  // namespace sbmpd::stream
