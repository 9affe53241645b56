#include "core/matching/clip_set.h"

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/json_file.h"

namespace sbmpd {

int ClipSet::Find(const std::string& name) const {
  for (size_t c = 0; c < clips.size(); ++c)
    if (clips[c].name == name) return static_cast<int>(c);
  return -1;
}

int64_t ClipSet::TotalFrames() const {
  int64_t n = 0;
  for (const Clip& c : clips) n += c.frames;
  return n;
}

ClipSet ReadClipSet(const std::filesystem::path& path, bool load_skeletons) {
  const std::string file = path.string();
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_object() || !j.contains("clips") || !j["clips"].is_array())
    throw Error(file, "expected an object with a \"clips\" array");
  double default_fps = 30.0;
  if (j.contains("fps")) {
    if (!j["fps"].is_number() || j["fps"].get<double>() <= 0) throw Error(file, "\"fps\" must be a positive number");
    default_fps = j["fps"].get<double>();
  }
  ClipSet set;
  for (size_t k = 0; k < j["clips"].size(); ++k) {
    const auto& jc = j["clips"][k];
    const std::string where = "clip " + std::to_string(k);
    if (!jc.is_object() || !jc.contains("name") || !jc["name"].is_string())
      throw Error(file, where + ": needs a \"name\" string");
    Clip clip;
    clip.name = jc["name"].get<std::string>();
    const std::string what = "clip '" + clip.name + "'";
    if (clip.name.empty()) throw Error(file, where + ": empty name");
    if (set.Find(clip.name) >= 0) throw Error(file, what + ": duplicate name");
    clip.fps = default_fps;
    if (jc.contains("fps")) {
      if (!jc["fps"].is_number() || jc["fps"].get<double>() <= 0) throw Error(file, what + ": \"fps\" must be positive");
      clip.fps = jc["fps"].get<double>();
    }
    int64_t declared = -1;
    if (jc.contains("frames")) {
      if (!jc["frames"].is_number_integer() || jc["frames"].get<int64_t>() < 0)
        throw Error(file, what + ": \"frames\" must be a non-negative integer");
      declared = jc["frames"].get<int64_t>();
    }
    if (jc.contains("skeleton")) {
      if (!jc["skeleton"].is_string()) throw Error(file, what + ": \"skeleton\" must be a path string");
      clip.skeleton_path = jc["skeleton"].get<std::string>();
      if (clip.skeleton_path.is_relative()) clip.skeleton_path = path.parent_path() / clip.skeleton_path;
    }
    if (load_skeletons || declared < 0) {
      if (clip.skeleton_path.empty()) throw Error(file, what + ": needs \"skeleton\" (a skeleton CSV)");
      clip.skeleton = ReadSkeletonCsv(clip.skeleton_path);
      clip.frames = static_cast<int64_t>(clip.skeleton.size());
      if (declared >= 0 && declared != clip.frames)
        throw Error(file, what + ": \"frames\" is " + std::to_string(declared) + " but " +
                              clip.skeleton_path.string() + " has " + std::to_string(clip.frames));
    } else {
      clip.frames = declared;
    }
    if (jc.contains("labels")) {
      if (!jc["labels"].is_object()) throw Error(file, what + ": \"labels\" must be an object");
      for (const auto& [label, ranges] : jc["labels"].items()) {
        const std::string lw = what + ": label '" + label + "'";
        // One range [first, last] or a list of them.
        nlohmann::json list = ranges;
        if (list.is_array() && list.size() == 2 && list[0].is_number()) list = nlohmann::json::array({ranges});
        if (!list.is_array()) throw Error(file, lw + ": expected [first, last] or a list of them");
        for (const auto& r : list) {
          if (!r.is_array() || r.size() != 2 || !r[0].is_number_integer() || !r[1].is_number_integer())
            throw Error(file, lw + ": expected [first, last] (0-based frame indices, inclusive)");
          FrameRange fr{r[0].get<int64_t>(), r[1].get<int64_t>()};
          if (fr.first < 0 || fr.last < fr.first || fr.last >= clip.frames)
            throw Error(file, lw + ": range [" + std::to_string(fr.first) + ", " + std::to_string(fr.last) +
                                  "] is outside the clip's " + std::to_string(clip.frames) + " frames");
          clip.labels[label].push_back(fr);
        }
      }
    }
    set.clips.push_back(std::move(clip));
  }
  if (set.clips.empty()) throw Error(file, "no clips");
  return set;
}

ClipSet ClipSetFromCsvs(const std::vector<std::filesystem::path>& csvs, double fps) {
  ClipSet set;
  for (const auto& p : csvs) {
    Clip clip;
    clip.name = p.stem().string();
    if (set.Find(clip.name) >= 0) throw Error(p.string(), "two clips named '" + clip.name + "' (file stems must differ)");
    clip.skeleton_path = p;
    clip.skeleton = ReadSkeletonCsv(p);
    clip.frames = static_cast<int64_t>(clip.skeleton.size());
    clip.fps = fps;
    set.clips.push_back(std::move(clip));
  }
  return set;
}

ClipSet LoadClips(const std::vector<std::string>& csvs, const std::string& clip_set_json, double fps) {
  if (!csvs.empty() && !clip_set_json.empty())
    throw Error("--clips", "give either skeleton CSVs or --clips SET.json, not both");
  if (!clip_set_json.empty()) return ReadClipSet(clip_set_json, true);
  if (csvs.empty()) throw Error("clips", "no clips: give skeleton CSVs or --clips SET.json");
  return ClipSetFromCsvs(std::vector<std::filesystem::path>(csvs.begin(), csvs.end()), fps);
}

CutSearchResult FindCutsInClipSet(const ClipSet& set, const CutSearchOptions& options) {
  std::vector<const std::vector<Pose>*> poses;
  for (const Clip& c : set.clips) poses.push_back(&c.skeleton.poses);
  return FindCutsBetweenClips(poses, options);
}

}  // namespace sbmpd
