#include "core/matching/motion_graph.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <unordered_map>
#include <utility>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/json_file.h"

namespace sbmpd {

std::vector<int64_t> StronglyConnectedComponents(const std::vector<int64_t>& offsets,
                                                 const std::vector<int64_t>& targets, int64_t* num_components) {
  const int64_t n = static_cast<int64_t>(offsets.size()) - 1;
  std::vector<int64_t> index(n, -1), low(n, 0), component(n, -1), stack;
  std::vector<uint8_t> on_stack(n, 0);
  std::vector<std::pair<int64_t, int64_t>> call;  // (node, next edge position)
  int64_t counter = 0, components = 0;
  for (int64_t s = 0; s < n; ++s) {
    if (index[s] != -1) continue;
    index[s] = low[s] = counter++;
    stack.push_back(s);
    on_stack[s] = 1;
    call.emplace_back(s, offsets[s]);
    while (!call.empty()) {
      const int64_t v = call.back().first;
      const int64_t e = call.back().second;
      if (e < offsets[v + 1]) {
        ++call.back().second;
        const int64_t w = targets[e];
        if (index[w] == -1) {
          index[w] = low[w] = counter++;
          stack.push_back(w);
          on_stack[w] = 1;
          call.emplace_back(w, offsets[w]);
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      if (low[v] == index[v]) {
        int64_t w;
        do {
          w = stack.back();
          stack.pop_back();
          on_stack[w] = 0;
          component[w] = components;
        } while (w != v);
        ++components;
      }
      call.pop_back();
      if (!call.empty()) low[call.back().first] = std::min(low[call.back().first], low[v]);
    }
  }
  if (num_components) *num_components = components;
  return component;
}

MotionGraph BuildMotionGraph(const std::vector<std::string>& clip_names, const std::vector<int64_t>& clip_frames,
                             std::vector<ClipCut> cuts) {
  MotionGraph g;
  g.clip_names = clip_names;
  g.clip_frames = clip_frames;
  g.clip_fps.assign(clip_frames.size(), 30.0);
  g.candidate_cuts = static_cast<int64_t>(cuts.size());
  const size_t num_clips = clip_frames.size();
  if (clip_names.size() != num_clips) throw Error("motion graph: clip names and frame counts differ in number");
  const std::vector<int64_t> first_node = ClipFirstNodes(clip_frames);
  const int64_t n = first_node.back();
  g.nodes_total = n;
  // Edges as (source, target) pairs, then CSR.
  std::vector<std::pair<int64_t, int64_t>> edges;
  for (size_t c = 0; c < num_clips; ++c)
    for (int64_t f = 0; f + 1 < clip_frames[c]; ++f) edges.emplace_back(first_node[c] + f, first_node[c] + f + 1);
  for (const ClipCut& cut : cuts) {
    if (cut.from_clip < 0 || cut.to_clip < 0 || static_cast<size_t>(cut.from_clip) >= num_clips ||
        static_cast<size_t>(cut.to_clip) >= num_clips || cut.from_frame < 0 || cut.to_frame < 0 ||
        cut.from_frame >= clip_frames[cut.from_clip] || cut.to_frame >= clip_frames[cut.to_clip])
      throw Error("motion graph: a cut names a frame outside its clip");
    if (cut.to_frame + 1 >= clip_frames[cut.to_clip]) continue;  // nothing plays after the cut
    edges.emplace_back(first_node[cut.from_clip] + cut.from_frame, first_node[cut.to_clip] + cut.to_frame + 1);
  }
  std::sort(edges.begin(), edges.end());
  std::vector<int64_t> offsets(n + 1, 0), targets;
  targets.reserve(edges.size());
  for (const auto& e : edges) {
    ++offsets[e.first + 1];
    targets.push_back(e.second);
  }
  for (int64_t v = 0; v < n; ++v) offsets[v + 1] += offsets[v];
  int64_t count = 0;
  const std::vector<int64_t> comp = StronglyConnectedComponents(offsets, targets, &count);
  std::vector<int64_t> size(count, 0), lowest(count, n);
  for (int64_t v = 0; v < n; ++v) {
    ++size[comp[v]];
    lowest[comp[v]] = std::min(lowest[comp[v]], v);
  }
  int64_t best = -1;
  for (int64_t k = 0; k < count; ++k) {
    bool cyclic = size[k] > 1;
    if (!cyclic) {  // a single frame counts only with a self-loop
      const int64_t v = lowest[k];
      for (int64_t e = offsets[v]; e < offsets[v + 1]; ++e) cyclic = cyclic || targets[e] == v;
    }
    if (!cyclic) continue;
    if (best < 0 || size[k] > size[best] || (size[k] == size[best] && lowest[k] < lowest[best])) best = k;
  }
  auto kept = [&](int64_t v) { return best >= 0 && comp[v] == best; };
  g.kept.assign(num_clips, {});
  for (size_t c = 0; c < num_clips; ++c) {
    for (int64_t f = 0; f < clip_frames[c]; ++f) {
      if (!kept(first_node[c] + f)) continue;
      ++g.nodes_kept;
      auto& runs = g.kept[c];
      if (!runs.empty() && runs.back().last + 1 == f) runs.back().last = f;
      else runs.push_back({f, f});
    }
  }
  // The usable cuts (checked above) with both ends kept, in the given order, compacted in place
  // (millions on a shoot day: no copy of them).
  size_t kept_cuts = 0;
  for (const ClipCut& cut : cuts) {
    if (cut.to_frame + 1 >= clip_frames[cut.to_clip]) continue;
    if (kept(first_node[cut.from_clip] + cut.from_frame) && kept(first_node[cut.to_clip] + cut.to_frame + 1))
      cuts[kept_cuts++] = cut;
  }
  cuts.resize(kept_cuts);
  g.cuts = std::move(cuts);
  return g;
}

MotionGraph BuildMotionGraph(const ClipSet& clips, const CutSearchOptions& options) {
  return BuildMotionGraph(clips, FindCutsInClipSet(clips, options), options);
}

MotionGraph BuildMotionGraph(const ClipSet& clips, CutSearchResult r, const CutSearchOptions& options) {
  std::vector<std::string> names;
  for (const Clip& c : clips.clips) names.push_back(c.name);
  const std::vector<int64_t> frames = ClipFrameCounts(clips);
  MotionGraph g = BuildMotionGraph(names, frames, std::move(r.cuts));
  for (size_t c = 0; c < clips.clips.size(); ++c) g.clip_fps[c] = clips.clips[c].fps;
  g.window_m = options.window_m;
  g.threshold = options.threshold;
  g.max_mean_joint_distance_m = options.max_mean_joint_distance_m;
  g.max_filtered_distance_m = r.max_filtered_distance_m;
  return g;
}

namespace {

struct ClipEdge {
  int64_t count = 0;
  double min_cost = 1e300;
};

std::map<std::pair<int, int>, ClipEdge> ClipEdges(const MotionGraph& g) {
  // Hashed while counting (millions of cuts, few clip pairs), ordered once at the end.
  std::unordered_map<int64_t, ClipEdge> hashed;
  const int64_t n = static_cast<int64_t>(g.clip_names.size());
  for (const ClipCut& c : g.cuts) {
    ClipEdge& e = hashed[static_cast<int64_t>(c.from_clip) * n + c.to_clip];
    ++e.count;
    e.min_cost = std::min(e.min_cost, c.cost);
  }
  std::map<std::pair<int, int>, ClipEdge> edges;
  for (const auto& [key, e] : hashed) edges[{static_cast<int>(key / n), static_cast<int>(key % n)}] = e;
  return edges;
}

int64_t KeptFrames(const MotionGraph& g, size_t c) {
  int64_t n = 0;
  for (const FrameRange& r : g.kept[c]) n += r.size();
  return n;
}

std::string DotQuote(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

std::string MotionGraphJson(const MotionGraph& g) {
  std::string out;
  WriteMotionGraphJson(g, [&](std::string_view piece) { out.append(piece); });
  return out;
}

void WriteMotionGraphJsonFile(const std::filesystem::path& path, const std::string& name, const MotionGraph& g) {
  WriteTextFile(path, name, [&](const TextSink& write) { WriteMotionGraphJson(g, write); });
}

void WriteMotionGraphJson(const MotionGraph& g, const TextSink& write) {
  nlohmann::json clips = nlohmann::json::array(), removed = nlohmann::json::array();
  for (size_t c = 0; c < g.clip_names.size(); ++c) {
    nlohmann::json runs = nlohmann::json::array();
    for (const FrameRange& r : g.kept[c]) runs.push_back({r.first, r.last});
    clips.push_back({{"name", g.clip_names[c]}, {"frames", g.clip_frames[c]}, {"fps", g.clip_fps[c]},
                     {"kept", runs}, {"kept_frames", KeptFrames(g, c)}});
    if (g.kept[c].empty()) removed.push_back(g.clip_names[c]);
  }
  const nlohmann::json cuts = nlohmann::json::array();  // filled as it is dumped (millions of cuts)
  const nlohmann::json j = {{"format", "sbmpd-motion-graph"}, {"version", 1}, {"window_m", g.window_m},
                            {"threshold", g.threshold},
                            {"max_mean_joint_distance_m", g.max_mean_joint_distance_m > 0
                                                              ? nlohmann::json(g.max_mean_joint_distance_m)
                                                              : nlohmann::json()},
                            {"max_filtered_distance_m", g.max_filtered_distance_m},
                            {"nodes_total", g.nodes_total}, {"nodes_kept", g.nodes_kept},
                            {"candidate_cuts", g.candidate_cuts}, {"kept_cuts", g.cuts.size()},
                            {"clips", clips}, {"removed_clips", removed}, {"cuts", cuts},
                            {"edges", "natural successors (clip, f) -> (clip, f + 1) inside each kept run, "
                                      "plus each cut (from_clip, from_frame) -> (to_clip, to_frame + 1)"}};
  WriteJsonFilled(j, {{"cuts", g.cuts.size(), [&](size_t k) {
                               const ClipCut& c = g.cuts[k];
                               return nlohmann::json{{"from_clip", g.clip_names[c.from_clip]},
                                                     {"from_frame", c.from_frame},
                                                     {"to_clip", g.clip_names[c.to_clip]},
                                                     {"to_frame", c.to_frame},
                                                     {"cost", c.cost},
                                                     {"distance_m", c.distance_m}};
                             }}}, write);
  write("\n");
}

std::string MotionGraphDot(const MotionGraph& g) {
  std::ostringstream out;
  out << "// sbmpd motion graph, clip level: " << g.nodes_kept << " of " << g.nodes_total
      << " frames in the largest strongly connected component, " << g.cuts.size() << " cuts\n";
  out << "digraph motion_graph {\n  rankdir=LR;\n  node [shape=box, fontname=\"Helvetica\"];\n"
         "  edge [fontname=\"Helvetica\", fontsize=10];\n";
  for (size_t c = 0; c < g.clip_names.size(); ++c) {
    const int64_t kept = KeptFrames(g, c);
    out << "  " << DotQuote(g.clip_names[c]) << " [label=" << DotQuote(g.clip_names[c] + "\\n" + std::to_string(kept) + " / " + std::to_string(g.clip_frames[c]) + " frames")
        << (kept == 0 ? ", style=dashed, color=gray, fontcolor=gray" : "") << "];\n";
  }
  for (const auto& [key, e] : ClipEdges(g)) {
    char label[64];
    std::snprintf(label, sizeof(label), "%lld cuts\\nmin %.3f", static_cast<long long>(e.count), e.min_cost);
    out << "  " << DotQuote(g.clip_names[key.first]) << " -> " << DotQuote(g.clip_names[key.second])
        << " [label=\"" << label << "\"];\n";
  }
  out << "}\n";
  return out.str();
}

void WriteMotionGraphPng(const std::filesystem::path& path, const MotionGraph& g) {
  const int size = 800, n = static_cast<int>(g.clip_names.size());
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  const double radius = n == 1 ? 0.0 : size * 0.33, node_r = 44;
  const cv::Point2d middle(size / 2.0, size / 2.0 + 16);
  std::vector<cv::Point2d> at(n);
  for (int c = 0; c < n; ++c) {
    const double a = -M_PI / 2 + 2 * M_PI * c / std::max(1, n);
    at[c] = middle + cv::Point2d(radius * std::cos(a), radius * std::sin(a));
  }
  const cv::Scalar ink(40, 40, 40), edge_ink(160, 90, 20), grey(170, 170, 170);
  auto text = [&](const std::string& s, cv::Point2d p, double scale, cv::Scalar colour) {
    int base = 0;
    const cv::Size ts = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    cv::putText(img, s, cv::Point(static_cast<int>(p.x - ts.width / 2.0), static_cast<int>(p.y + ts.height / 2.0)),
                cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
  };
  for (const auto& [key, e] : ClipEdges(g)) {
    char label[48];
    std::snprintf(label, sizeof(label), "%lld (%.2f)", static_cast<long long>(e.count), e.min_cost);
    if (key.first == key.second) {  // loops within a clip: a ring outside the node
      const cv::Point2d dir = n == 1 ? cv::Point2d(0, -1) : (at[key.first] - middle) / radius;
      const cv::Point2d c = at[key.first] + dir * (node_r + 14);
      cv::circle(img, c, 18, edge_ink, 2, cv::LINE_AA);
      text(label, c + dir * 34, 0.45, edge_ink);
      continue;
    }
    const cv::Point2d a = at[key.first], b = at[key.second];
    const cv::Point2d d = (b - a) / cv::norm(b - a), side(-d.y * 8, d.x * 8);  // offset: both directions visible
    const cv::Point2d p0 = a + d * node_r + side, p1 = b - d * node_r + side;
    cv::arrowedLine(img, p0, p1, edge_ink, 1, cv::LINE_AA, 0, 14.0 / cv::norm(p1 - p0));
    // The label sits near the source end, where edges from one node fan out and overlap least.
    text(label, p0 + (p1 - p0) * 0.22 + side * 1.6, 0.4, edge_ink);
  }
  for (int c = 0; c < n; ++c) {
    const bool removed = g.kept[c].empty();
    cv::circle(img, at[c], static_cast<int>(node_r), cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
    cv::circle(img, at[c], static_cast<int>(node_r), removed ? grey : ink, 2, cv::LINE_AA);
    text(g.clip_names[c], at[c] - cv::Point2d(0, 9), 0.5, removed ? grey : ink);
    text(std::to_string(KeptFrames(g, c)) + "/" + std::to_string(g.clip_frames[c]), at[c] + cv::Point2d(0, 12), 0.42,
         removed ? grey : ink);
  }
  char title[160];
  std::snprintf(title, sizeof(title), "motion graph: %lld/%lld frames kept, %zu cuts (count, min cost)",
                static_cast<long long>(g.nodes_kept), static_cast<long long>(g.nodes_total), g.cuts.size());
  cv::putText(img, title, cv::Point(12, 24), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw Error(path.string(), "cannot encode PNG");
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

void StageMotionGraphFiles(OutputSet& out, const MotionGraph& graph, const std::string& json_path,
                           const std::string& dot_path, const std::string& png_path) {
  if (!json_path.empty()) WriteMotionGraphJsonFile(out.Stage(json_path), json_path, graph);  // gigabytes on a shoot day
  if (!dot_path.empty()) out.Write(dot_path, MotionGraphDot(graph));
  if (!png_path.empty()) WriteMotionGraphPng(out.Stage(png_path), graph);
}

}  // namespace sbmpd
