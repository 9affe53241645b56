#include "core/pipeline/triangulate.h"

#include <algorithm>
#include <string>

#include "core/camera/calibration.h"
#include "core/io/error.h"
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

TriangulatedPeople TriangulateSessionPeople(const KeypointSession& session, const TriangulationConfig& config,
                                            int people, const std::filesystem::path& keypoints, Progress* progress) {
  if (people < 2 && people != kPeopleAuto)
    throw Error("--people", "several performers means 2 or more (or auto), not " + std::to_string(people));
  TriangulatedPeople take;
  take.result = TriangulateKeypointFolderPeople(session.cameras, session.folder, ToTriangulationOptions(config),
                                                people, progress, &session.model, ToAssociationOptions(config));
  if (people == kPeopleAuto && take.result.people.empty())
    throw Error(keypoints.string(), "--people auto: no performer seen in 3 views or more for " +
                                        std::to_string(kMinAutoFrames) + " frames");
  int seen = 0, first_missing = 0;
  for (size_t k = 0; k < take.result.found.size(); ++k) {
    const auto& f = take.result.found[k];
    const bool any = std::find(f.begin(), f.end(), 1) != f.end();
    seen += any;
    if (!any && !first_missing) first_missing = static_cast<int>(k) + 1;
  }
  if (people != kPeopleAuto && seen < people)
    throw Error(keypoints.string(), std::to_string(people) + " performers asked for (--people), but " +
                                        std::to_string(seen) + " found in the views (performer " +
                                        std::to_string(first_missing) + " never seen)");
  for (SequenceTriangulation& p : take.result.people) take.gaps.push_back(FillGaps(&p.skeleton, config.max_gap));
  return take;
}

}  // namespace sbmpd
