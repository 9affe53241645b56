// Temporal ground truth (TGT, method.md section 6): how alike two frames of the avatar really are.
//
// For frames r and s of the concatenated clips, C(r, s) is the mean over all V vertices of
// || x_r - T(x_s) ||, with T the up-axis alignment of similarity/alignment.h computed in closed
// form over all vertices (the same formula as AlignYaw: yaw_aligned_b_to_a with b = frame s):
//   T(p') = Rz(theta) (p' - c_s) + c_r,  theta = atan2(sum (y x' - x y'), sum (x x' + y y'))
// over coordinates centred on each frame's x-y vertex mean (z untouched). C is symmetric with a
// zero diagonal. Then the detector's temporal filter (same m) is applied within each clip pair
// block (the window never crosses from one clip into the next), and the result is normalised by
// its maximum over the whole matrix. The filtered metres (not normalised) are the strict
// protocol's truth (method.md 6b).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/groundtruth/vertices.h"
#include "core/io/npy.h"

namespace sbmpd {

// Which float kernel VertexDistanceMatrix uses: kAuto = AVX2+FMA when the CPU has it, else the
// portable 16-lane code (which compilers vectorise for the target's baseline).
enum class TgtKernel { kAuto, kPortable };

// C(r, s) in metres for all frames of `v`: multithreaded (threads = 0: DefaultThreadCount()),
// float kernel over SoA arrays, upper triangle computed and mirrored. `progress_rows` (optional)
// is called with the number of rows finished, from worker threads.
MatrixRM VertexDistanceMatrix(const VertexSequence& v, int threads = 0,
                              const std::function<void(int64_t)>& progress_rows = nullptr,
                              TgtKernel kernel = TgtKernel::kAuto);

// The kernel kAuto resolves to on this CPU: "avx2-fma" or "portable".
const char* TgtKernelName(TgtKernel kernel = TgtKernel::kAuto);

// The same in double precision, one pair at a time with atan2/cos/sin, one thread: the
// reference the fast version is tested and benchmarked against.
MatrixRM VertexDistanceMatrixReference(const VertexSequence& v);

// C for one pair of frames (double precision, reference formula).
double VertexFrameDistance(const float* frame_r, const float* frame_s, int64_t vertices);

struct TemporalGroundTruth {
  MatrixRM metres;      // filtered, metres: the strict protocol's truth
  MatrixRM normalized;  // metres / max_metres: the poster's protocol's truth, in [0, 1]
  double max_metres = 0;
};

// C -> TemporalFilterBlocks (similarity/temporal_filter.h, the clips along both axes) -> NormalizeByMax.
TemporalGroundTruth ComputeTgt(const VertexSequence& v, const std::vector<int64_t>& clip_frames, int window_m,
                               int threads = 0, const std::function<void(int64_t)>& progress_rows = nullptr);

}  // namespace sbmpd
