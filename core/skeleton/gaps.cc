#include "core/skeleton/gaps.h"

#include "core/io/error.h"

namespace sbmpd {

GapReport FillGaps(SkeletonSequence* seq, int max_gap) {
  GapReport report;
  const size_t n = seq->size();
  if (seq->frame_numbers.size() != n) throw Error("skeleton", "frame numbers and poses differ in length");
  for (size_t f = 1; f < n; ++f) {
    if (seq->frame_numbers[f] <= seq->frame_numbers[f - 1]) {
      throw Error("skeleton", "frame numbers not increasing at frame " + std::to_string(seq->frame_numbers[f]));
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    long long last = -1;  // position of the last frame with the joint present
    for (size_t f = 0; f < n; ++f) {
      if (!JointPresent(seq->poses[f], j)) continue;
      const long long first_missing = last + 1;
      if (static_cast<long long>(f) > first_missing) {  // a run of missing rows before f
        if (last < 0) {
          ++report.gaps_left;  // leading: nothing to interpolate from
        } else {
          const long long a = seq->frame_numbers[static_cast<size_t>(last)], b = seq->frame_numbers[f];
          if (max_gap > 0 && b - a - 1 <= max_gap) {
            const Eigen::Vector3d pa = seq->poses[static_cast<size_t>(last)][j], pb = seq->poses[f][j];
            for (size_t k = static_cast<size_t>(first_missing); k < f; ++k) {
              const double t = double(seq->frame_numbers[k] - a) / double(b - a);
              seq->poses[k][j] = (1.0 - t) * pa + t * pb;
              ++report.joints_filled;
            }
            ++report.gaps_filled;
          } else {
            ++report.gaps_left;
          }
        }
      }
      last = static_cast<long long>(f);
    }
    if (last >= 0 && static_cast<size_t>(last + 1) < n) ++report.gaps_left;  // trailing
  }
  return report;
}

}  // namespace sbmpd
