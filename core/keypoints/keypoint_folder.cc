#include "core/keypoints/keypoint_folder.h"

#include <algorithm>
#include <map>

#include "core/io/error.h"

namespace sbmpd {

KeypointFolder ScanKeypointFolder(const std::filesystem::path& root, const std::vector<Camera>& cameras) {
  namespace fs = std::filesystem;
  const std::string r = root.string();
  if (!fs::exists(root)) throw Error(r, "keypoint folder does not exist");
  if (!fs::is_directory(root)) throw Error(r, "not a folder (expected one subfolder per camera)");
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < cameras.size(); ++i) by_name[cameras[i].name] = static_cast<int>(i);

  std::vector<fs::path> subfolders;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory()) subfolders.push_back(e.path());
  }
  std::sort(subfolders.begin(), subfolders.end());
  if (subfolders.empty()) throw Error(r, "no camera subfolders (expected one per calibrated camera)");

  KeypointFolder out;
  out.root = root;
  std::vector<bool> has_folder(cameras.size(), false);
  for (const auto& sub : subfolders) {
    const std::string name = sub.filename().string();
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      throw Error(sub.string(), "camera folder has no camera named '" + name + "' in the calibration");
    }
    CameraFolder view;
    view.camera_index = it->second;
    view.folder = sub;
    for (const auto& e : fs::directory_iterator(sub)) {
      if (!e.is_regular_file() || e.path().extension() != ".json") continue;
      const long long frame = FrameNumberFromFileName(e.path().filename().string());
      if (frame < 0) throw Error(e.path().string(), "file name has no frame number");
      view.files.emplace_back(frame, e.path());
    }
    if (view.files.empty()) throw Error(sub.string(), "camera folder holds no .json keypoint files");
    std::sort(view.files.begin(), view.files.end());
    for (size_t i = 1; i < view.files.size(); ++i) {
      if (view.files[i].first == view.files[i - 1].first) {
        throw Error(view.files[i].second.string(), "frame number " + std::to_string(view.files[i].first) +
                                                       " also used by " + view.files[i - 1].second.filename().string());
      }
    }
    has_folder[it->second] = true;
    out.views.push_back(std::move(view));
  }
  std::sort(out.views.begin(), out.views.end(),
            [](const CameraFolder& a, const CameraFolder& b) { return a.camera_index < b.camera_index; });
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (!has_folder[i]) out.cameras_without_folder.push_back(cameras[i].name);
  }
  std::vector<long long> frames;
  for (const auto& v : out.views) for (const auto& f : v.files) frames.push_back(f.first);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  out.frame_numbers = std::move(frames);
  return out;
}

std::vector<PersonKeypoints> LoadFrameDetections(const KeypointFolder& folder, size_t num_cameras,
                                                 size_t frame_pos) {
  std::vector<PersonKeypoints> out(num_cameras);
  const long long frame = folder.frame_numbers.at(frame_pos);
  for (const auto& view : folder.views) {
    auto it = std::lower_bound(view.files.begin(), view.files.end(), std::make_pair(frame, std::filesystem::path()),
                               [](const auto& a, const auto& b) { return a.first < b.first; });
    if (it == view.files.end() || it->first != frame) continue;
    std::vector<PersonKeypoints> people = ReadOpenPoseJson(it->second);
    const int best = MostConfidentPerson(people);
    if (best >= 0) out[static_cast<size_t>(view.camera_index)] = std::move(people[static_cast<size_t>(best)]);
  }
  return out;
}

}  // namespace sbmpd
