// Gap policy for triangulated skeletons (ours; docs/formats.md "Gaps"): a joint missing for a
// short run of frames between two frames where it is present is linearly interpolated (in frame
// number, so frames absent from the sequence count towards the gap's length); a longer run, or a
// run at the start or end of the sequence (nothing to interpolate towards), stays missing, and the
// similarity step (method.md section 4) then excludes that joint for those frames.
// Default: gaps of up to 5 frames (0.17 s at 30 fps, shorter than a step's swing phase) are filled.
// Pose2Sim fills gaps below 10 frames at 60 fps (cubic) by default: the same duration.
#pragma once

#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct GapReport {
  long long joints_filled = 0;  // (frame, joint) cells interpolated
  long long gaps_filled = 0;    // runs interpolated
  long long gaps_left = 0;      // runs left missing (too long, or at an end); a joint never
                                // present in the sequence (e.g. BODY_25B has no eyes here) is no gap
};

// Interpolates, in place, every interior run of missing frames of each joint whose length (in
// frame numbers: next_present - last_present - 1) is at most `max_gap` frames. max_gap <= 0 fills
// nothing. `seq.frame_numbers` must be strictly increasing (sbmpd::Error otherwise).
GapReport FillGaps(SkeletonSequence* seq, int max_gap);

}  // namespace sbmpd
