// The streaming search's per-row vector kernels (core/pipeline/streaming.cc): the neighbourhood
// minima of LocalMinima (core/matching/match_points.h) row by row, the finite maximum and NaN
// count of S', and the candidate test. Each gives exactly the scalar test's values (clones per
// instruction set, no reassociation: built with -O3 -ffp-contract=off, core/CMakeLists.txt).
// Internal to the streaming path.
#pragma once

#include <cstdint>
#include <vector>

namespace sbmpd::stream {

// h[j] = min over d = -M..M of x[j + d] (NaN never compares smaller, so h is never NaN).
void MinShifts(double* __restrict h, const double* __restrict x, int M, int64_t n);
// h[j - c0], j in [c0, c1): MinShifts over the offsets d with 0 <= j + d < cols.
void RowWindowMin(double* h, const double* x, int64_t c0, int64_t c1, int64_t cols, int M);
// *max = max(*max, the finite values of v) and *nans += their NaNs (*max >= 0).
void FiniteMaxAndNans(const double* __restrict v, int64_t n, double* max, int64_t* nans);
// mask[j] = 1 where v[j] is finite and not below by more than tau the minimum over the rows' h.
void WindowMask(uint8_t* __restrict mask, const double* __restrict v, const double* const* h, int rows, double tau,
                int64_t n);
// The columns that WindowMask lets through, ascending, into `cand`; returns their number.
int64_t RowCandidates(const double* v, const double* const* h, int rows, double tau, int64_t n,
                      std::vector<uint8_t>& mask, std::vector<int32_t>& cand);

}  // namespace sbmpd::stream
