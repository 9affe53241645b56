// Video Textures' diagonal filter (method.md section 5, Schödl et al. 2000):
//   S'(i, j) = sum_{k=-m}^{m-1} w_k S(i+k, j+k),  w_k = C(2m-1, k+m) / 2^(2m-1),
// so a match must also agree over the m frames before and after. m = 2 gives 1,3,3,1 / 8.
// Where the window leaves the matrix, or S is undefined (NaN), the remaining taps are used,
// renormalised; with no taps left S' is NaN. S' is symmetric when S is. m = 0 is the identity
// (the "no temporal filter" ablation).
#pragma once

#include <cstdint>
#include <vector>

#include "core/io/npy.h"

namespace sbmpd {

// The 2m binomial weights w_{-m} .. w_{m-1} (summing to 1), computed so that they stay finite for
// every m. Empty for m = 0. Throws sbmpd::Error for m outside
// [0, kMaxTemporalWindowM] (1000: the function's own bound; the study config, and so every command,
// allows 0 .. 100, docs/limits.md).
std::vector<double> TemporalFilterWeights(int m);

MatrixRM TemporalFilter(const MatrixRM& S, int m);

// A window onto S of one block: S(a, b) = data[(a - row0) * stride + (b - col0)].
struct FilterWindow {
  const double* data;
  int64_t row0, col0, stride;
  double at(int64_t a, int64_t b) const { return data[(a - row0) * stride + (b - col0)]; }
};

// S'(i, j) for (i, j) in [r0, r1) x [c0, c1) of a block of `rows` x `cols`, written to
// out[(i - r0) * out_stride + (j - c0)], from S on a window that holds every tap (i + k, j + k),
// k in [-m, m), inside the block; w = TemporalFilterWeights(m). The one implementation of the
// filter: TemporalFilter runs it row by row and the streaming path (core/pipeline/streaming.h)
// tile by tile, so both give the same values to the last bit.
void TemporalFilterRegion(const FilterWindow& s, int64_t rows, int64_t cols, int m, const std::vector<double>& w,
                          int64_t r0, int64_t r1, int64_t c0, int64_t c1, double* out, int64_t out_stride);

// The temporal filter applied to each block [row clip a] x [column clip b] separately, so the
// window never crosses from one clip into the next (a clip set's concatenated matrix: the
// detector's S' and the ground truth alike). `row_frames` / `col_frames` are the clips' frame
// counts in order; throws sbmpd::Error when they do not add up to the matrix's size.
MatrixRM TemporalFilterBlocks(const MatrixRM& S, const std::vector<int64_t>& row_frames,
                              const std::vector<int64_t>& col_frames, int m);

// Divides by the maximum finite entry (the "matrix under study"), giving [0, 1]; NaN stays NaN.
// Returns the maximum through `max_out` (0 leaves the matrix unchanged).
MatrixRM NormalizeByMax(const MatrixRM& S, double* max_out = nullptr);

}  // namespace sbmpd
