#include "core/similarity/temporal_filter.h"

#include <cmath>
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

void TemporalFilterRegion(const FilterWindow& s, int64_t rows, int64_t cols, int m, const std::vector<double>& w,
                          int64_t r0, int64_t r1, int64_t c0, int64_t c1, double* out, int64_t out_stride) {
  for (int64_t i = r0; i < r1; ++i) {
    double* o = out + (i - r0) * out_stride - c0;
    if (m == 0) {
      for (int64_t j = c0; j < c1; ++j) o[j] = s.at(i, j);
      continue;
    }
    for (int64_t j = c0; j < c1; ++j) {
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
      o[j] = wsum > 0 ? sum / wsum : std::nan("");
    }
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
