#include "core/similarity/temporal_filter.h"

#include <cmath>
#include <stdexcept>

#include "core/io/error.h"
#include "core/io/parallel.h"

namespace sbmpd {

std::vector<double> TemporalFilterWeights(int m) {
  if (m < 0) throw std::invalid_argument("temporal window m must be >= 0");
  std::vector<double> w;
  if (m == 0) return w;
  const int n = 2 * m - 1;
  double c = 1.0;  // C(n, 0)
  for (int k = 0; k <= n; ++k) {
    w.push_back(c / std::ldexp(1.0, n));
    c = c * (n - k) / (k + 1);
  }
  return w;
}

MatrixRM TemporalFilter(const MatrixRM& S, int m) {
  if (m == 0) return S;
  const std::vector<double> w = TemporalFilterWeights(m);
  const int64_t rows = S.rows(), cols = S.cols();
  MatrixRM out(rows, cols);
  ParallelFor(0, rows, [&](int64_t i) {
    for (int64_t j = 0; j < cols; ++j) {
      double sum = 0, wsum = 0;
      for (int k = -m; k < m; ++k) {
        const int64_t a = i + k, b = j + k;
        if (a < 0 || b < 0 || a >= rows || b >= cols) continue;
        const double v = S(a, b);
        if (std::isnan(v)) continue;
        const double wk = w[static_cast<size_t>(k + m)];
        sum += wk * v;
        wsum += wk;
      }
      out(i, j) = wsum > 0 ? sum / wsum : std::nan("");
    }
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
