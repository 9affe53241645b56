#include "core/matching/playlist.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/json_file.h"
#include "core/io/limits.h"

namespace sbmpd {

bool PlaylistEntry::operator==(const PlaylistEntry& o) const {
  return step == o.step && clip == o.clip && first == o.first && last == o.last && transition == o.transition &&
         cut_from == o.cut_from && cut_to == o.cut_to && cut_cost == o.cut_cost && blend_in == o.blend_in &&
         blend_out == o.blend_out;
}

bool Playlist::operator==(const Playlist& o) const {
  return fps == o.fps && blend_margin_frames == o.blend_margin_frames && script == o.script && clips == o.clips &&
         entries == o.entries;
}

int64_t Playlist::TotalFrames() const {
  int64_t n = 0;
  for (const auto& e : entries) n += e.frames();
  return n;
}

double Playlist::TotalCutCost() const {
  double c = 0;
  for (const auto& e : entries) c += e.transition == "cut" ? e.cut_cost : 0.0;
  return c;
}

int64_t Playlist::Cuts() const {
  int64_t n = 0;
  for (const auto& e : entries) n += e.transition == "cut";
  return n;
}

std::string PlaylistJson(const Playlist& p) {
  nlohmann::json clips = nlohmann::json::array(), entries = nlohmann::json::array();
  for (const auto& c : p.clips) clips.push_back({{"name", c.name}, {"frames", c.frames}});
  int64_t record = 0;
  for (const auto& e : p.entries) {
    nlohmann::json je = {{"step", e.step}, {"clip", e.clip}, {"first", e.first}, {"last", e.last},
                         {"frames", e.frames()}, {"record_in", record}, {"transition", e.transition},
                         {"blend_in", e.blend_in}, {"blend_out", e.blend_out}};
    if (e.transition == "cut") {
      je["cut"] = {{"from_frame", e.cut_from}, {"to_frame", e.cut_to}, {"cost", e.cut_cost}};
    }
    record += e.frames();
    entries.push_back(je);
  }
  const nlohmann::json j = {{"format", "sbmpd-playlist"}, {"version", 1}, {"fps", p.fps},
                            {"blend_margin_frames", p.blend_margin_frames}, {"script", p.script},
                            {"total_frames", p.TotalFrames()}, {"duration_s", p.TotalFrames() / p.fps},
                            {"cuts", p.Cuts()}, {"total_cut_cost", p.TotalCutCost()},
                            {"clips", clips}, {"entries", entries}};
  return DumpJson(j) + "\n";
}

Playlist ParsePlaylistJson(const std::string& text, const std::string& src) {
  const nlohmann::json j = ParseJsonText(text, src);
  try {
    if (!j.is_object() || j.value("format", "") != "sbmpd-playlist")
      throw Error(src, "not an sbmpd playlist (\"format\" must be \"sbmpd-playlist\")");
    Playlist p;
    p.fps = JsonNumber(j, "fps", 1e-6, 1e6, src, "");
    if (!(p.fps > 0)) throw Error(src, "\"fps\" must be positive");
    p.blend_margin_frames = j.contains("blend_margin_frames") ? JsonInteger(j, "blend_margin_frames", 0, kMaxFrames, src, "") : 0;
    p.script = j.value("script", std::string());
    std::set<std::string> names;
    for (const auto& c : j.at("clips")) {
      PlaylistClip clip{c.at("name").get<std::string>(), JsonInteger(c, "frames", 0, kMaxFrames, src, "clip " + Quoted(c.at("name").get<std::string>()) + ": ")};
      if (!names.insert(clip.name).second) throw Error(src, "two clips named " + Quoted(clip.name));
      p.clips.push_back(clip);
    }
    size_t k = 0;
    for (const auto& je : j.at("entries")) {
      const std::string where = "entry " + std::to_string(k) + ": ";
      PlaylistEntry e;
      e.step = je.value("step", std::string());
      e.clip = je.at("clip").get<std::string>();
      e.first = JsonInteger(je, "first", 0, kMaxFrames, src, where);
      e.last = JsonInteger(je, "last", 0, kMaxFrames, src, where);
      e.transition = je.value("transition", std::string(k == 0 ? "start" : "continue"));
      e.blend_in = je.contains("blend_in") ? JsonInteger(je, "blend_in", 0, kMaxFrames, src, where) : 0;
      e.blend_out = je.contains("blend_out") ? JsonInteger(je, "blend_out", 0, kMaxFrames, src, where) : 0;
      if (e.transition == "cut") {
        const auto& jc = je.at("cut");
        e.cut_from = JsonInteger(jc, "from_frame", -1, kMaxFrames, src, where + "cut ");
        e.cut_to = JsonInteger(jc, "to_frame", -1, kMaxFrames, src, where + "cut ");
        e.cut_cost = JsonNumber(jc, "cost", -1e300, 1e300, src, where + "cut ");
      } else if (e.transition != "start" && e.transition != "continue") {
        throw Error(src, where + "unknown transition " + Quoted(e.transition));
      }
      if (e.last < e.first) throw Error(src, where + "empty frame range (last < first)");
      p.entries.push_back(e);
      ++k;
    }
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw Error(src, "malformed playlist: " + Printable(e.what(), 200));
  }
}

Playlist ReadPlaylistJson(const std::filesystem::path& path) { return ParsePlaylistJson(ReadFile(path), path.string()); }

std::string PlaylistCsv(const Playlist& p) {
  std::ostringstream out;
  out << "event,step,clip,first,last,frames,record_in,record_out,transition,cut_from,cut_to,cut_cost,blend_in,blend_out\n";
  int64_t record = 0;
  auto quoted = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  for (size_t k = 0; k < p.entries.size(); ++k) {
    const auto& e = p.entries[k];
    char cost[32] = "";
    if (e.transition == "cut") std::snprintf(cost, sizeof(cost), "%.17g", e.cut_cost);
    out << k + 1 << ',' << quoted(e.step) << ',' << quoted(e.clip) << ',' << e.first << ',' << e.last << ','
        << e.frames() << ',' << record << ',' << record + e.frames() - 1 << ',' << e.transition << ','
        << (e.transition == "cut" ? std::to_string(e.cut_from) : "") << ','
        << (e.transition == "cut" ? std::to_string(e.cut_to) : "") << ',' << cost << ',' << e.blend_in << ','
        << e.blend_out << '\n';
    record += e.frames();
  }
  return out.str();
}

MeshingCost ComputeMeshingCost(const Playlist& p, double cost_per_frame) {
  MeshingCost m;
  m.cost_per_frame = cost_per_frame;
  std::map<std::string, size_t> index;
  for (const auto& c : p.clips) {
    index[c.name] = m.clips.size();
    m.clips.push_back({c.name, c.frames, 0, {}});
    m.captured_frames += c.frames;
  }
  for (const auto& e : p.entries) {
    const auto it = index.find(e.clip);
    if (it == index.end()) throw Error("playlist: entry names clip '" + e.clip + "', which its clip list lacks");
    auto& clip = m.clips[it->second];
    if (e.first < 0 || e.last >= clip.captured)
      throw Error("playlist: entry " + e.clip + "[" + std::to_string(e.first) + ", " + std::to_string(e.last) +
                  "] leaves the clip's " + std::to_string(clip.captured) + " frames");
    clip.ranges.push_back({std::max<int64_t>(0, e.first - e.blend_in), std::min(clip.captured - 1, e.last + e.blend_out)});
    m.output_frames += e.frames();
  }
  for (auto& clip : m.clips) {
    std::sort(clip.ranges.begin(), clip.ranges.end(),
              [](const FrameRange& a, const FrameRange& b) { return a.first != b.first ? a.first < b.first : a.last < b.last; });
    std::vector<FrameRange> merged;
    for (const auto& r : clip.ranges) {
      if (!merged.empty() && r.first <= merged.back().last + 1) merged.back().last = std::max(merged.back().last, r.last);
      else merged.push_back(r);
    }
    clip.ranges = merged;
    for (const auto& r : merged) clip.meshed += r.size();
    m.meshed_frames += clip.meshed;
  }
  m.captured_cost = static_cast<double>(m.captured_frames) * cost_per_frame;
  m.meshed_cost = static_cast<double>(m.meshed_frames) * cost_per_frame;
  m.ratio = m.meshed_frames > 0 ? static_cast<double>(m.captured_frames) / static_cast<double>(m.meshed_frames) : 0.0;
  return m;
}

std::string MeshingCostJson(const MeshingCost& m) {
  nlohmann::json clips = nlohmann::json::array();
  for (const auto& c : m.clips) {
    nlohmann::json ranges = nlohmann::json::array();
    for (const auto& r : c.ranges) ranges.push_back({r.first, r.last});
    clips.push_back({{"name", c.name}, {"captured_frames", c.captured}, {"meshed_frames", c.meshed}, {"meshed_ranges", ranges}});
  }
  const nlohmann::json j = {{"format", "sbmpd-meshing-cost"}, {"version", 1},
                            {"captured_frames", m.captured_frames}, {"meshed_frames", m.meshed_frames},
                            {"output_frames", m.output_frames}, {"cost_per_frame", m.cost_per_frame},
                            {"captured_cost", m.captured_cost}, {"meshed_cost", m.meshed_cost},
                            {"ratio", m.ratio}, {"clips", clips}};
  return DumpJson(j) + "\n";
}

}  // namespace sbmpd
