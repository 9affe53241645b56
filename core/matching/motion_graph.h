// Motion graph over a set of clips (Kovar, Gleicher & Pighin 2002, "Motion Graphs"; method.md
// section 7): nodes are frames; edges are the natural successors (c, f) -> (c, f + 1) and the
// chosen cuts, a cut (c, i) -> (d, j) being the edge (c, i) -> (d, j + 1) (play c up to i, then d
// from j + 1). Pruned to the largest strongly connected component, so that no walk through the
// graph reaches a dead end.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/json_file.h"
#include "core/io/output_set.h"
#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"

namespace sbmpd {

// Strongly connected components of a directed graph in CSR form (edges of node v are
// targets[offsets[v] .. offsets[v+1]-1]); Tarjan's algorithm, iterative (no recursion, so a
// 100 000-frame chain is fine). Returns the component id of every node; ids are assigned in the
// order Tarjan completes components (a reverse topological order of the condensation).
std::vector<int64_t> StronglyConnectedComponents(const std::vector<int64_t>& offsets,
                                                 const std::vector<int64_t>& targets,
                                                 int64_t* num_components = nullptr);

struct MotionGraph {
  std::vector<std::string> clip_names;
  std::vector<int64_t> clip_frames;
  std::vector<double> clip_fps;
  int64_t candidate_cuts = 0;                  // cuts before pruning
  std::vector<ClipCut> cuts;                   // cuts with both ends in the kept component
  std::vector<std::vector<FrameRange>> kept;   // per clip: runs of frames in the component
  int64_t nodes_total = 0, nodes_kept = 0;
  // Search parameters, written into the outputs (set by BuildMotionGraph from its options).
  int window_m = 0;
  double threshold = 0, max_filtered_distance_m = 0;
  double max_mean_joint_distance_m = 0;  // 0 = criterion off
};

// Builds the frame graph of `clip_frames` with the given cuts and prunes it to its largest
// strongly connected component (ties: the one holding the lowest frame; a single frame without a
// self-loop is not a component worth keeping, so a graph without any cycle comes back empty).
// Cuts whose target frame j is a clip's last frame lead nowhere and are dropped.
// `cuts` is taken by value: move a large list in, and the kept cuts reuse its storage.
MotionGraph BuildMotionGraph(const std::vector<std::string>& clip_names, const std::vector<int64_t>& clip_frames,
                             std::vector<ClipCut> cuts);

// Cuts for the whole clip set (FindCutsBetweenClips) and the pruned graph over them.
MotionGraph BuildMotionGraph(const ClipSet& clips, const CutSearchOptions& options);
// The pruned graph over the clip set's cuts `found` (FindCutsInClipSet's, or the streaming
// path's StreamCutsInClipSet, core/pipeline/stream_clips.h), searched with `options`.
MotionGraph BuildMotionGraph(const ClipSet& clips, CutSearchResult found, const CutSearchOptions& options);

// Exports (each written atomically): the graph as JSON (docs/formats.md "Motion graph"), the
// clip-level graph as Graphviz DOT (one node per clip, one edge per ordered clip pair holding kept
// cuts, labelled with their number and lowest cost; pruned clips dashed), and the same clip-level
// graph drawn as a small PNG (OpenCV; no Graphviz needed).
std::string MotionGraphJson(const MotionGraph& graph);
// The same text handed to `write` piece by piece (core/io/json_file.h), in bounded memory: a
// shoot day's graph holds tens of millions of cuts, gigabytes of JSON.
void WriteMotionGraphJson(const MotionGraph& graph, const TextSink& write);
// WriteMotionGraphJson into the staged output file `path` (errors name `name`, the final path).
void WriteMotionGraphJsonFile(const std::filesystem::path& path, const std::string& name, const MotionGraph& graph);
std::string MotionGraphDot(const MotionGraph& graph);
void WriteMotionGraphPng(const std::filesystem::path& path, const MotionGraph& graph);
// Stages the graph's files into `out` (each path empty = not asked for): the JSON (streamed), the
// DOT file and the PNG, for `sbmpd graph` and `sbmpd library graph`.
void StageMotionGraphFiles(OutputSet& out, const MotionGraph& graph, const std::string& json_path,
                           const std::string& dot_path, const std::string& png_path);

}  // namespace sbmpd
