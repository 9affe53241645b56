// Triangulation of a whole keypoint folder, frame-parallel, with the diagnostics a user needs
// ("which camera is bad?"): per camera the joints it offered, used and had rejected, and its
// median reprojection error.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/camera/camera.h"
#include "core/io/progress.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/skeleton/skeleton.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {

struct CameraDiagnostics {
  std::string name;
  long long offered = 0;    // observations at or above min_confidence
  long long used = 0;       // kept in the final solve
  long long rejected = 0;   // dropped by the robust step
  double median_reprojection_px = std::nan("");  // over the observations used
};

struct TriangulationSummary {
  long long frames = 0;
  long long joints_total = 0;         // frames x 25
  long long joints_triangulated = 0;
  long long joints_too_few_views = 0;
  long long joints_degenerate = 0;
  double median_reprojection_px = std::nan("");
  std::vector<CameraDiagnostics> cameras;  // calibration order
  std::vector<std::string> cameras_without_folder;
};

struct SequenceTriangulation {
  SkeletonSequence skeleton;  // extras: <Joint>_views and <Joint>_err_px (RMS reprojection, px)
  TriangulationSummary summary;
};

// Per-frame detections source: given a frame position, returns one PersonKeypoints per camera.
using DetectionLoader = std::function<std::vector<PersonKeypoints>(size_t frame_pos)>;

// Triangulates `num_frames` frames (frame numbers given) on DefaultThreadCount() threads.
SequenceTriangulation TriangulateSequence(const std::vector<Camera>& cameras,
                                          const std::vector<long long>& frame_numbers,
                                          const DetectionLoader& load, const TriangulationOptions& options,
                                          Progress* progress = nullptr);

// Convenience: scan + load a keypoint folder and triangulate it.
SequenceTriangulation TriangulateKeypointFolder(const std::vector<Camera>& cameras, const KeypointFolder& folder,
                                                const TriangulationOptions& options, Progress* progress = nullptr);

}  // namespace sbmpd
