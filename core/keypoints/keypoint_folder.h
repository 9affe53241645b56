// A keypoint folder: one subfolder per camera, each holding one OpenPose JSON file per frame
// (docs/formats.md). Subfolders are matched to calibration cameras by name.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/camera/camera.h"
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
};

// Scans `root`. Throws sbmpd::Error naming the folder when: it does not exist; it has no camera
// subfolders; a subfolder has no calibrated camera of its name; a subfolder holds no .json files;
// two files of one subfolder carry the same frame number; or a file name has no frame number.
KeypointFolder ScanKeypointFolder(const std::filesystem::path& root, const std::vector<Camera>& cameras);

// The detections of every camera at frame_numbers[frame_pos]: one entry per calibration camera
// (indexed like `cameras`), empty when that camera has no file or no person for the frame. When a
// view holds several people, the one with the highest mean confidence is kept.
std::vector<PersonKeypoints> LoadFrameDetections(const KeypointFolder& folder, size_t num_cameras,
                                                 size_t frame_pos);

}  // namespace sbmpd
