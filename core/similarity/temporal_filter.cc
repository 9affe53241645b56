#include "core/similarity/temporal_filter.h"

#include <cmath>
#include <stdexcept>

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
