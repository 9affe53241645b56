// The triangulation step (method.md section 3) assembled once: `sbmpd triangulate` and the Python
// module's `triangulate` both open a session (calibration, keypoint model, camera folders) and
// triangulate it here, so they resolve the same options from the same study config.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera.h"
#include "core/config/study_config.h"
#include "core/io/progress.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/keypoints/keypoint_model.h"
#include "core/skeleton/gaps.h"
#include "core/triangulation/sequence.h"

namespace sbmpd {

// What a triangulation reads before it starts: the calibrated cameras, the keypoint model
// (triangulation.model, from `models_file` or the built-in models when empty) and the camera
// folders matched to the cameras.
struct KeypointSession {
  std::vector<Camera> cameras;
  std::vector<std::string> rig_warnings;  // RigGeometryWarnings(cameras), for the caller to show
  KeypointModel model;
  KeypointFolder folder;
};

// Throws sbmpd::Error naming the file for a bad calibration, model file or keypoint folder.
KeypointSession OpenKeypointSession(const std::filesystem::path& calibration, const std::filesystem::path& keypoints,
                                    const TriangulationConfig& config, const std::filesystem::path& models_file = {});

struct TriangulatedTake {
  SequenceTriangulation result;  // the skeleton with gaps of up to triangulation.max_gap filled
  GapReport gaps;
};

// Triangulates every frame of the session with the options of `config` (the performer's floor
// position at first sight, when given, replaces the volume's centre in the association).
TriangulatedTake TriangulateSession(const KeypointSession& session, const TriangulationConfig& config,
                                    const std::optional<Eigen::Vector2d>& performer_at = std::nullopt,
                                    Progress* progress = nullptr);

// Several performers (issue 26): `people` >= 2 performers, or kPeopleAuto (every person the views
// show), each followed with its own track (TriangulatePeopleSequences), each skeleton's gaps
// filled. Throws sbmpd::Error naming the keypoint folder when a performer is never found (more
// people asked for than the views show), or auto finds nobody.
struct TriangulatedPeople {
  PeopleSequenceTriangulation result;
  std::vector<GapReport> gaps;  // per performer
};
TriangulatedPeople TriangulateSessionPeople(const KeypointSession& session, const TriangulationConfig& config,
                                            int people, const std::filesystem::path& keypoints,
                                            Progress* progress = nullptr);

}  // namespace sbmpd
