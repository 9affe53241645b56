#include "core/keypoints/keypoint_folder.h"

#include <algorithm>
#include <cctype>
#include <map>

#include "core/io/error.h"

namespace sbmpd {

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  auto digit = [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)) != 0; };
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      size_t is = i, js = j;  // skip leading zeros, then compare by length and digits
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int cmp = a.compare(is, ie - is, b, js, je - js);
      if (cmp != 0) return cmp < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "01" after "1": deterministic
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

namespace {

enum class EntryKind { kFolder, kFile, kOther };

// The entries of `folder` with what each is (symbolic links followed), sorted by name for
// determinism. Filesystem errors (no permission, a symbolic-link loop, an entry that vanished)
// become sbmpd::Error naming the entry, never std::filesystem::filesystem_error.
std::vector<std::pair<std::filesystem::path, EntryKind>> ListFolder(const std::filesystem::path& folder) {
  namespace fs = std::filesystem;
  std::vector<std::pair<fs::path, EntryKind>> out;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) throw Error(folder.string(), "cannot list the folder: " + ec.message());
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) break;
    const fs::path p = it->path();
    const fs::file_status st = fs::status(p, ec);
    if (st.type() == fs::file_type::not_found) {  // a dangling link: not a file of the folder
      ec.clear();
      continue;
    }
    if (ec) throw Error(p.string(), "cannot read: " + ec.message());
    out.emplace_back(p, fs::is_directory(st) ? EntryKind::kFolder : fs::is_regular_file(st) ? EntryKind::kFile : EntryKind::kOther);
  }
  if (ec) throw Error(folder.string(), "cannot list the folder: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

KeypointFolder ScanKeypointFolder(const std::filesystem::path& root, const std::vector<Camera>& cameras) {
  namespace fs = std::filesystem;
  const std::string r = root.string();
  std::error_code ec;
  const fs::file_status root_status = fs::status(root, ec);
  if (root_status.type() == fs::file_type::not_found) throw Error(r, "keypoint folder does not exist");
  if (ec) throw Error(r, "cannot read: " + ec.message());
  if (!fs::is_directory(root_status)) throw Error(r, "not a folder (expected one subfolder per camera)");
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < cameras.size(); ++i) by_name[cameras[i].name] = static_cast<int>(i);

  std::vector<fs::path> subfolders;
  for (const auto& [path, kind] : ListFolder(root))
    if (kind == EntryKind::kFolder) subfolders.push_back(path);
  std::sort(subfolders.begin(), subfolders.end(), [](const fs::path& a, const fs::path& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  if (subfolders.empty()) throw Error(r, "no camera subfolders (expected one per calibrated camera)");

  KeypointFolder out;
  out.root = root;
  // Exact names when every subfolder has one; by order when none has and the counts agree.
  std::vector<int> assigned(subfolders.size(), -1);
  size_t named = 0;
  for (size_t s = 0; s < subfolders.size(); ++s) {
    auto it = by_name.find(subfolders[s].filename().string());
    if (it != by_name.end()) {
      assigned[s] = it->second;
      ++named;
    }
  }
  if (named == 0 && subfolders.size() == cameras.size()) {
    out.matched_by_order = true;
    for (size_t s = 0; s < subfolders.size(); ++s) assigned[s] = static_cast<int>(s);
  }
  std::vector<bool> has_folder(cameras.size(), false);
  for (size_t s = 0; s < subfolders.size(); ++s) {
    const fs::path& sub = subfolders[s];
    const std::string name = sub.filename().string();
    if (assigned[s] < 0) {
      std::string why;
      if (named == 0) {
        why = " (no folder is named like a camera, and matching by order needs as many folders as cameras: " +
              std::to_string(subfolders.size()) + " folders, " + std::to_string(cameras.size()) + " cameras)";
      }
      throw Error(sub.string(), "camera folder has no camera named " + Quoted(name) + " in the calibration" + why);
    }
    CameraFolder view;
    view.camera_index = assigned[s];
    view.folder = sub;
    for (const auto& [path, kind] : ListFolder(sub)) {
      if (kind != EntryKind::kFile || path.extension() != ".json") continue;
      const long long frame = FrameNumberFromFileName(path.filename().string());
      if (frame < 0) throw Error(path.string(), "file name has no frame number (or more than 18 digits)");
      view.files.emplace_back(frame, path);
    }
    if (view.files.empty()) throw Error(sub.string(), "camera folder holds no .json keypoint files");
    std::sort(view.files.begin(), view.files.end());
    for (size_t i = 1; i < view.files.size(); ++i) {
      if (view.files[i].first == view.files[i - 1].first) {
        throw Error(view.files[i].second.string(), "frame number " + std::to_string(view.files[i].first) +
                                                       " also used by " + view.files[i - 1].second.filename().string());
      }
    }
    has_folder[static_cast<size_t>(assigned[s])] = true;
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

namespace {

const std::filesystem::path* FileOfFrame(const CameraFolder& view, long long frame) {
  auto it = std::lower_bound(view.files.begin(), view.files.end(), std::make_pair(frame, std::filesystem::path()),
                             [](const auto& a, const auto& b) { return a.first < b.first; });
  if (it == view.files.end() || it->first != frame) return nullptr;
  return &it->second;
}

}  // namespace

std::vector<std::vector<PersonKeypoints>> LoadFramePeople(const KeypointFolder& folder, size_t num_cameras,
                                                          size_t frame_pos, const KeypointModel* model) {
  std::vector<std::vector<PersonKeypoints>> out(num_cameras);
  const long long frame = folder.frame_numbers.at(frame_pos);
  const int n = model ? model->num_keypoints() : kNumJoints;
  for (const auto& view : folder.views) {
    const std::filesystem::path* file = FileOfFrame(view, frame);
    if (!file) continue;
    std::vector<PersonKeypoints> people = ReadOpenPoseJson(*file, n);
    if (model && !model->identity) for (auto& p : people) p = MapToBody25(*model, p);
    out[static_cast<size_t>(view.camera_index)] = std::move(people);
  }
  return out;
}

std::vector<PersonKeypoints> LoadFrameDetections(const KeypointFolder& folder, size_t num_cameras,
                                                 size_t frame_pos, const KeypointModel* model) {
  std::vector<std::vector<PersonKeypoints>> people = LoadFramePeople(folder, num_cameras, frame_pos, model);
  std::vector<PersonKeypoints> out(num_cameras);
  for (size_t c = 0; c < num_cameras; ++c) {
    const int best = MostConfidentPerson(people[c]);
    if (best >= 0) out[c] = std::move(people[c][static_cast<size_t>(best)]);
  }
  return out;
}

}  // namespace sbmpd
