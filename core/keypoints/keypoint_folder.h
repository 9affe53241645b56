// A keypoint folder: one subfolder per camera, each holding one OpenPose JSON file per frame
// (docs/formats.md). Subfolders are matched to calibration cameras by name when every subfolder
// is named like a calibrated camera; when none is (Pose2Sim's `cam01_json` beside `cam_01`) and
// there are as many subfolders as cameras, by order, as Pose2Sim does: subfolders in natural
// order (digit runs compared as numbers) to cameras in calibration-file order.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/camera/camera.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/openpose_json.h"

namespace sbmpd {

struct CameraFolder {
  int camera_index = -1;                 // into the calibration's camera list
  std::filesystem::path folder;
  std::vector<std::pair<long long, std::filesystem::path>> files;  // (frame number, file), sorted
};

struct KeypointFolder {
  std::filesystem::path root;
  std::vector<CameraFolder> views;            // in calibration order
  std::vector<std::string> cameras_without_folder;  // calibrated but absent: reported, skipped
  std::vector<long long> frame_numbers;       // sorted union over views
  bool matched_by_order = false;              // true: folder names differ from the camera names
};

// "a" < "b" in natural order: runs of digits compare as numbers ("cam2" < "cam10").
bool NaturalLess(const std::string& a, const std::string& b);

// Scans `root`. Throws sbmpd::Error naming the folder when: it does not exist; it has no camera
// subfolders; a subfolder has no calibrated camera of its name (unless no subfolder is named like a
// camera and their counts are equal: then matched by order, see above); a subfolder holds no .json
// files; two files of one subfolder carry the same frame number; or a file name has no frame number.
KeypointFolder ScanKeypointFolder(const std::filesystem::path& root, const std::vector<Camera>& cameras);

// The detections of every camera at frame_numbers[frame_pos]: one entry per calibration camera
// (indexed like `cameras`), empty when that camera has no file or no person for the frame. When a
// view holds several people, the one with the highest mean confidence is kept (the single-person
// rule; `sbmpd triangulate` uses LoadFramePeople and person_association.h instead, so bystanders
// are told apart). `model` (nullptr = BODY_25) gives the files' keypoint count and their map onto
// BODY_25.
std::vector<PersonKeypoints> LoadFrameDetections(const KeypointFolder& folder, size_t num_cameras,
                                                 size_t frame_pos, const KeypointModel* model = nullptr);

// Every person of every camera at frame_numbers[frame_pos], mapped to BODY_25: one list per
// calibration camera (indexed like `cameras`), empty when that camera has no file or nobody.
std::vector<std::vector<PersonKeypoints>> LoadFramePeople(const KeypointFolder& folder, size_t num_cameras,
                                                          size_t frame_pos, const KeypointModel* model = nullptr);

}  // namespace sbmpd
