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
