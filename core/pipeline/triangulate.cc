#include "core/pipeline/triangulate.h"

#include "core/camera/calibration.h"
#include "core/pipeline/options.h"

namespace sbmpd {

KeypointSession OpenKeypointSession(const std::filesystem::path& calibration, const std::filesystem::path& keypoints,
                                    const TriangulationConfig& config, const std::filesystem::path& models_file) {
  KeypointSession s;
  s.cameras = ReadCalibrationToml(calibration);
  s.rig_warnings = RigGeometryWarnings(s.cameras);
  s.model = LoadKeypointModel(config.model, models_file);
  s.folder = ScanKeypointFolder(keypoints, s.cameras);
  return s;
}

TriangulatedTake TriangulateSession(const KeypointSession& session, const TriangulationConfig& config,
                                    const std::optional<Eigen::Vector2d>& performer_at, Progress* progress) {
  AssociationOptions association = ToAssociationOptions(config);
  if (performer_at) association.performer_floor_hint = *performer_at;
  TriangulatedTake take;
  take.result = TriangulateKeypointFolder(session.cameras, session.folder, ToTriangulationOptions(config), progress,
                                          &session.model, association);
  take.gaps = FillGaps(&take.result.skeleton, config.max_gap);
  return take;
}

}  // namespace sbmpd
