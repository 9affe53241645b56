#include "core/similarity/temporal_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/io/error.h"
#include "core/io/limits.h"

namespace sbmpd {
namespace {

TEST(TemporalFilter, BinomialWeights) {
  EXPECT_EQ(TemporalFilterWeights(1), (std::vector<double>{0.5, 0.5}));
  EXPECT_EQ(TemporalFilterWeights(2), (std::vector<double>{1 / 8.0, 3 / 8.0, 3 / 8.0, 1 / 8.0}));
  EXPECT_EQ(TemporalFilterWeights(3), (std::vector<double>{1 / 32.0, 5 / 32.0, 10 / 32.0, 10 / 32.0, 5 / 32.0, 1 / 32.0}));
  EXPECT_TRUE(TemporalFilterWeights(0).empty());
}

MatrixRM Random(int n, int m, unsigned seed, bool symmetric) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 3);
  MatrixRM S(n, m);
  for (int i = 0; i < n; ++i) for (int j = 0; j < m; ++j) S(i, j) = u(rng);
  if (symmetric) {
    for (int i = 0; i < n; ++i) for (int j = 0; j < i; ++j) S(i, j) = S(j, i);
  }
  return S;
}

TEST(TemporalFilter, InteriorIsTheDiagonalWeightedSum) {
  const MatrixRM S = Random(12, 9, 1, false);
  const MatrixRM F = TemporalFilter(S, 2);
  const int i = 5, j = 4;
  const double want = (S(3, 2) + 3 * S(4, 3) + 3 * S(5, 4) + S(6, 5)) / 8.0;
  EXPECT_NEAR(F(i, j), want, 1e-15);
  EXPECT_EQ(TemporalFilter(S, 0), S);
}

TEST(TemporalFilter, BordersRenormaliseTheTapsThatExist) {
  const MatrixRM S = Random(6, 6, 2, false);
  const MatrixRM F = TemporalFilter(S, 2);
  // (0, 0): taps k = 0, 1 exist (weights 3/8, 1/8).
  EXPECT_NEAR(F(0, 0), (3 * S(0, 0) + S(1, 1)) / 4.0, 1e-15);
  // (5, 3): taps k = -2, -1, 0 exist (1/8, 3/8, 3/8).
  EXPECT_NEAR(F(5, 3), (S(3, 1) + 3 * S(4, 2) + 3 * S(5, 3)) / 7.0, 1e-15);
  // Undefined entries are skipped the same way.
  MatrixRM H = S;
  H(3, 3) = std::nan("");
  const MatrixRM G = TemporalFilter(H, 1);
  EXPECT_NEAR(G(3, 3), S(2, 2), 1e-15);  // only k = -1 remains
  MatrixRM all_nan = MatrixRM::Constant(3, 3, std::nan(""));
  EXPECT_TRUE(std::isnan(TemporalFilter(all_nan, 2)(1, 1)));
}

// The filter by its definition (sum over the taps inside the matrix and defined, renormalised).
double Direct(const MatrixRM& S, int m, int64_t i, int64_t j) {
  const std::vector<double> w = TemporalFilterWeights(m);
  double sum = 0, wsum = 0;
  for (int k = -m; k < m; ++k) {
    const int64_t a = i + k, b = j + k;
    if (a < 0 || b < 0 || a >= S.rows() || b >= S.cols() || std::isnan(S(a, b))) continue;
    sum += w[static_cast<size_t>(k + m)] * S(a, b);
    wsum += w[static_cast<size_t>(k + m)];
  }
  return wsum > 0 ? sum / wsum : std::nan("");
}

// Every entry is written and right, also where no column has all its taps inside (a matrix
// narrower than the window) and for a region at the right edge (the streaming path's last tile):
// both once left entries unwritten.
TEST(TemporalFilter, NarrowMatricesAndRightEdgeRegionsAreFilledByTheDefinition) {
  for (int m : {1, 2, 3}) {
    for (int cols : {1, 2, 3, 4, 5, 6, 9}) {
      const MatrixRM S = Random(14, cols, 10 + cols, false);
      const MatrixRM F = TemporalFilter(S, m);
      for (int64_t i = 0; i < S.rows(); ++i)
        for (int64_t j = 0; j < S.cols(); ++j)
          ASSERT_NEAR(F(i, j), Direct(S, m, i, j), 1e-12) << "m " << m << " cols " << cols << " (" << i << ", " << j << ")";
      // Regions of one column each, from the left edge to the right.
      const std::vector<double> w = TemporalFilterWeights(m);
      const FilterWindow window{S.data(), 0, 0, S.cols()};
      for (int64_t c0 = 0; c0 < S.cols(); ++c0) {
        std::vector<double> out(static_cast<size_t>(S.rows()), -1.0);
        TemporalFilterRegion(window, S.rows(), S.cols(), m, w, 0, S.rows(), c0, c0 + 1, out.data(), 1);
        for (int64_t i = 0; i < S.rows(); ++i)
          ASSERT_NEAR(out[static_cast<size_t>(i)], Direct(S, m, i, c0), 1e-12) << "m " << m << " column " << c0;
      }
    }
  }
}

TEST(TemporalFilter, SymmetricInSymmetricOut) {
  const MatrixRM S = Random(30, 30, 3, true);
  for (int m : {1, 2, 3}) {
    const MatrixRM F = TemporalFilter(S, m);
    for (int i = 0; i < 30; ++i) for (int j = 0; j < 30; ++j) EXPECT_EQ(F(i, j), F(j, i));
  }
}

TEST(TemporalFilter, NormalisationByMaximum) {
  MatrixRM S = Random(8, 8, 4, false);
  S(2, 2) = std::nan("");
  double mx = 0;
  const MatrixRM N = NormalizeByMax(S, &mx);
  double want = 0;
  for (int i = 0; i < S.size(); ++i) if (std::isfinite(S.data()[i])) want = std::max(want, S.data()[i]);
  EXPECT_EQ(mx, want);
  double got_max = 0;
  for (int i = 0; i < N.size(); ++i) {
    if (std::isfinite(N.data()[i])) {
      EXPECT_GE(N.data()[i], 0.0);
      EXPECT_LE(N.data()[i], 1.0);
      got_max = std::max(got_max, N.data()[i]);
    }
  }
  EXPECT_EQ(got_max, 1.0);
  EXPECT_TRUE(std::isnan(N(2, 2)));
}

// Regression (issue 12): --window 511..1000 gave all-NaN weights (the binomial overflowed).
TEST(TemporalFilter, WideWindowsStayFiniteAndBounded) {
  for (int m : {510, 511, 512, 600, kMaxTemporalWindowM}) {
    const std::vector<double> w = TemporalFilterWeights(m);
    ASSERT_EQ(w.size(), static_cast<size_t>(2 * m));
    double sum = 0;
    for (double x : w) {
      ASSERT_TRUE(std::isfinite(x)) << m;
      sum += x;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12) << m;
    EXPECT_DOUBLE_EQ(w[m - 1], w[m]) << m;  // symmetric, peaked in the middle
  }
  MatrixRM S = MatrixRM::Constant(30, 30, 2.0);
  const MatrixRM F = TemporalFilter(S, 700);
  EXPECT_TRUE(F.allFinite());
  EXPECT_NEAR(F(10, 12), 2.0, 1e-12);
  EXPECT_THROW(TemporalFilterWeights(kMaxTemporalWindowM + 1), Error);
  EXPECT_THROW(TemporalFilterWeights(-1), Error);
}
}  // namespace
}  // namespace sbmpd
