#include "core/similarity/temporal_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/io/error.h"
#include "core/io/limits.h"
#include "core/io/parallel.h"

namespace sbmpd {

std::vector<double> TemporalFilterWeights(int m) {
  if (m < 0 || m > kMaxTemporalWindowM)
    throw Error("temporal window m", std::to_string(m) + " is outside [0, " + std::to_string(kMaxTemporalWindowM) +
                                         "] (docs/limits.md)");
  std::vector<double> w;
  if (m == 0) return w;
  // Row n = 2m - 1 of Pascal's triangle halved at each row: w_n[k] = (w_{n-1}[k-1] + w_{n-1}[k]) / 2.
  // Exact (dyadic) wherever C(n, k) fits a double's mantissa, as C(n, k) / 2^n was, and never
  // overflows (the product C(n, k) * (n - k) of the old recurrence did from m = 511 on: NaN weights).
  const int n = 2 * m - 1;
  w.assign(1, 1.0);
  for (int row = 1; row <= n; ++row) {
    w.push_back(0.0);
    for (int k = row; k > 0; --k) w[k] = (w[k] + w[k - 1]) / 2;
    w[0] /= 2;
  }
  return w;
}

namespace {

// o[j] = (((0 + w[0] src[0][j]) + w[1] src[1][j]) + ...) / wsum over the taps, in tap order (the
// order of every other way this file sums them, so all give the same bits); the row is read and
// written once instead of once a tap. A power-of-two wsum (1 for every m whose weights are exact
// dyadic) divides as the multiplication by its exact reciprocal, which rounds the same real
// number, so gives the same bits. This file is built with -ffp-contract=off (core/CMakeLists.txt),
// so no clone fuses a product into an FMA and every clone gives the bits of the scalar code.
template <int kTaps>
__attribute__((always_inline)) inline bool FilterTapsFixed(double* __restrict o, const double* const* src, const double* w,
                                                          double wsum, double inv, int64_t n) {
  const double* __restrict x[kTaps];
  double wk[kTaps];
  for (int k = 0; k < kTaps; ++k) x[k] = src[k], wk[k] = w[k];
  int bad = 0;
  if (inv > 0) {
    for (int64_t j = 0; j < n; ++j) {
      double acc = 0;
      for (int k = 0; k < kTaps; ++k) acc += wk[k] * x[k][j];
      o[j] = acc * inv;
      bad |= !(std::abs(o[j]) <= std::numeric_limits<double>::max());
    }
  } else {
    for (int64_t j = 0; j < n; ++j) {
      double acc = 0;
      for (int k = 0; k < kTaps; ++k) acc += wk[k] * x[k][j];
      o[j] = acc / wsum;
      bad |= !(std::abs(o[j]) <= std::numeric_limits<double>::max());
    }
  }
  return bad != 0;
}

// Any number of taps: in chunks whose partial sums stay in L1, each tap a vectorised pass.
__attribute__((always_inline)) inline bool FilterTapsChunked(double* __restrict o, const double* const* src,
                                                            const double* w, int taps, double wsum, int64_t n) {
  constexpr int64_t kChunk = 128;
  alignas(64) double acc[kChunk];
  for (int64_t j0 = 0; j0 < n; j0 += kChunk) {
    const int64_t len = std::min(kChunk, n - j0);
    for (int64_t j = 0; j < len; ++j) acc[j] = 0;
    for (int k = 0; k < taps; ++k) {
      const double wk = w[k];
      const double* __restrict x = src[k] + j0;
      for (int64_t j = 0; j < len; ++j) acc[j] += wk * x[j];
    }
    for (int64_t j = 0; j < len; ++j) o[j0 + j] = acc[j] / wsum;
  }
  return true;  // the caller checks every entry
}

// Returns false when every o[j] is finite.
__attribute__((target_clones("avx512f", "avx2", "default")))
bool FilterTaps(double* __restrict o, const double* const* src, const double* w, int taps, double wsum, int64_t n) {
  int e = 0;
  const bool pow2 = std::frexp(wsum, &e) == 0.5 && e - 1 > -1000 && e - 1 < 1000;
  const double inv = pow2 ? std::ldexp(1.0, 1 - e) : 0.0;  // 1 / wsum, exact
  switch (taps) {
    case 2: return FilterTapsFixed<2>(o, src, w, wsum, inv, n);
    case 4: return FilterTapsFixed<4>(o, src, w, wsum, inv, n);
    case 6: return FilterTapsFixed<6>(o, src, w, wsum, inv, n);
    case 8: return FilterTapsFixed<8>(o, src, w, wsum, inv, n);
    case 10: return FilterTapsFixed<10>(o, src, w, wsum, inv, n);
    default: return FilterTapsChunked(o, src, w, taps, wsum, n);
  }
}

}  // namespace

void TemporalFilterRegion(const FilterWindow& s, int64_t rows, int64_t cols, int m, const std::vector<double>& w,
                          int64_t r0, int64_t r1, int64_t c0, int64_t c1, double* out, int64_t out_stride) {
  // The entry with every tap inside the block and defined: sum_k w_k S(i+k, j+k) / sum_k w_k, the
  // sums in k order (as below, so both give the same bits).
  double wsum_full = 0;
  for (int k = -m; k < m; ++k) wsum_full += w[static_cast<size_t>(k + m)];
  auto general = [&](int64_t i, int64_t j) {
    double sum = 0, wsum = 0;
    for (int k = -m; k < m; ++k) {
      const int64_t a = i + k, b = j + k;
      if (a < 0 || b < 0 || a >= rows || b >= cols) continue;
      const double v = s.at(a, b);
      if (std::isnan(v)) continue;
      const double wk = w[static_cast<size_t>(k + m)];
      sum += wk * v;
      wsum += wk;
    }
    return wsum > 0 ? sum / wsum : std::nan("");
  };
  std::vector<const double*> taps;
  for (int64_t i = r0; i < r1; ++i) {
    double* o = out + (i - r0) * out_stride - c0;
    if (m == 0) {
      for (int64_t j = c0; j < c1; ++j) o[j] = s.at(i, j);
      continue;
    }
    // Columns whose taps all lie inside the block, vectorised over j (k outer keeps each entry's
    // order of additions); an entry whose sum is not finite had an undefined tap: redone in full.
    const bool row_inside = i - m >= 0 && i + m - 1 < rows;
    const int64_t lo = row_inside ? std::max<int64_t>(c0, m) : c1, hi = row_inside ? std::min<int64_t>(c1, cols - m + 1) : c1;
    for (int64_t j = c0; j < std::min(lo, c1); ++j) o[j] = general(i, j);
    if (lo < hi) {
      // sum / wsum_full is finite exactly when the sum is, or else general() gives the same
      // value from the same defined taps (an overflowing quotient): redo only the non-finite ones.
      taps.resize(static_cast<size_t>(2 * m));
      for (int k = -m; k < m; ++k) taps[static_cast<size_t>(k + m)] = &s.data[(i + k - s.row0) * s.stride + (k - s.col0)] + lo;
      if (FilterTaps(o + lo, taps.data(), w.data(), 2 * m, wsum_full, hi - lo))
        for (int64_t j = lo; j < hi; ++j)
          if (!std::isfinite(o[j])) o[j] = general(i, j);
    }
    // The columns right of the vectorised ones (all of [lo, c1) when there are none: a region at
    // the block's right edge, or a block narrower than the window).
    for (int64_t j = lo < hi ? hi : std::min(lo, c1); j < c1; ++j) o[j] = general(i, j);
  }
}

MatrixRM TemporalFilter(const MatrixRM& S, int m) {
  if (m == 0) return S;
  const std::vector<double> w = TemporalFilterWeights(m);
  const int64_t rows = S.rows(), cols = S.cols();
  MatrixRM out(rows, cols);
  const FilterWindow window{S.data(), 0, 0, cols};
  ParallelFor(0, rows, [&](int64_t i) {
    TemporalFilterRegion(window, rows, cols, m, w, i, i + 1, 0, cols, out.data() + i * cols, cols);
  }, 8);
  return out;
}

MatrixRM TemporalFilterBlocks(const MatrixRM& S, const std::vector<int64_t>& row_frames,
                              const std::vector<int64_t>& col_frames, int m) {
  std::vector<int64_t> row_start{0}, col_start{0};
  for (int64_t f : row_frames) row_start.push_back(row_start.back() + f);
  for (int64_t f : col_frames) col_start.push_back(col_start.back() + f);
  if (row_start.back() != S.rows() || col_start.back() != S.cols())
    throw Error("clip layout: the clips hold " + std::to_string(row_start.back()) + " x " +
                std::to_string(col_start.back()) + " frames but the matrix is " + std::to_string(S.rows()) + " x " +
                std::to_string(S.cols()));
  if (row_frames.size() == 1 && col_frames.size() == 1) return TemporalFilter(S, m);
  MatrixRM out(S.rows(), S.cols());
  for (size_t a = 0; a < row_frames.size(); ++a) {
    for (size_t b = 0; b < col_frames.size(); ++b) {
      if (row_frames[a] == 0 || col_frames[b] == 0) continue;
      const MatrixRM block = S.block(row_start[a], col_start[b], row_frames[a], col_frames[b]);
      out.block(row_start[a], col_start[b], row_frames[a], col_frames[b]) = TemporalFilter(block, m);
    }
  }
  return out;
}

MatrixRM NormalizeByMax(const MatrixRM& S, double* max_out) {
  double mx = 0;
  for (int64_t i = 0; i < S.size(); ++i) {
    const double v = S.data()[i];
    if (std::isfinite(v) && v > mx) mx = v;
  }
  if (max_out) *max_out = mx;
  if (mx <= 0) return S;
  return S / mx;
}

}  // namespace sbmpd
