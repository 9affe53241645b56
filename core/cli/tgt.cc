// sbmpd tgt: avatar vertices of one or more clips -> temporal ground truth matrix (method.md 6).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/cli/validators.h"
#include "core/io/output_set.h"
#include "core/cli/config_args.h"
#include "core/groundtruth/gltf_skin.h"
#include "core/groundtruth/tgt.h"
#include "core/pipeline/evaluate.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/json_file.h"
#include "core/io/npy.h"
#include "core/io/parallel.h"
#include "core/io/progress.h"

namespace sbmpd::cli {
namespace {

namespace fs = std::filesystem;

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::vector<std::string> inputs;
  std::string output, metres, clips;
  int threads = 0;
  double fps = 0;
  bool from_glb = false, json = false, quiet = false, float32 = false;
};

struct Clip {
  std::string name, source;
  VertexSequence vertices;
};

// A clip folder's clip.json "fps" and "frames" (when present).
void ReadClipJson(const fs::path& dir, double* fps, int64_t* frames) {
  const fs::path p = dir / "clip.json";
  if (!fs::exists(p)) return;
  const nlohmann::json j = ReadJsonFile(p);
  if (j.contains("fps") && j["fps"].is_number()) *fps = j["fps"].get<double>();
  if (j.contains("frames") && j["frames"].is_number_integer()) *frames = j["frames"].get<int64_t>();
}

Clip LoadClip(const std::string& input, const Options& o) {
  const fs::path p(input);
  Clip c;
  if (fs::is_directory(p)) {
    c.name = p.filename().empty() ? p.parent_path().filename().string() : p.filename().string();
    double fps = 30;
    int64_t frames = -1;
    ReadClipJson(p, &fps, &frames);
    if (o.fps > 0) fps = o.fps;
    if (o.from_glb) {
      c.source = (p / "avatar.glb").string();
      if (!fs::exists(c.source)) throw Error(c.source, "no such file (a clip folder exported by blender_scripts/export_clip.py)");
      c.vertices = ReadVerticesGltf(c.source, fps, frames);
    } else {
      c.source = (p / "vertices.npy").string();
      if (!fs::exists(c.source)) throw Error(c.source, "no such file (a clip folder exported by blender_scripts/export_clip.py)");
      c.vertices = ReadVerticesNpy(c.source);
    }
    return c;
  }
  if (!fs::exists(p)) throw Error(input, "no such file or folder");
  c.source = input;
  c.name = p.stem().string();
  const std::string ext = p.extension().string();
  if (ext == ".glb" || ext == ".gltf") {
    double fps = 30;
    int64_t frames = -1;
    ReadClipJson(p.parent_path().empty() ? fs::path(".") : p.parent_path(), &fps, &frames);
    if (o.fps > 0) fps = o.fps;
    c.vertices = ReadVerticesGltf(p, fps, frames);
  } else {
    c.vertices = ReadVerticesNpy(p);
  }
  if (c.name == "vertices" || c.name == "avatar") c.name = fs::absolute(p).parent_path().filename().string();
  return c;
}

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const int window = config.evaluation.tgt_window_m;
  std::vector<Clip> clips;
  for (const auto& in : o.inputs) clips.push_back(LoadClip(in, o));
  std::vector<VertexSequence> seqs;
  std::vector<std::string> names;
  std::vector<int64_t> frames;
  for (auto& c : clips) {
    for (const auto& n : names) {
      if (n == c.name) c.name += "_" + std::to_string(names.size());
    }
    names.push_back(c.name);
    frames.push_back(c.vertices.frames);
    seqs.push_back(std::move(c.vertices));
  }
  int64_t all_frames = 0;
  for (int64_t f : frames) all_frames += f;
  const int64_t vertices = seqs.empty() ? 0 : seqs.front().vertices;  // the same in every clip (checked)

  const int threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  Progress progress("tgt", all_frames, "rows", !o.quiet && !o.json);
  const auto t0 = std::chrono::steady_clock::now();
  const TemporalGroundTruth t = GroundTruth(std::move(seqs), std::vector<std::string>(o.inputs.begin(), o.inputs.end()),
                                            config, threads, [&](int64_t n) { progress.Add(n); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.Finish();
  const double pairs = static_cast<double>(all_frames) * static_cast<double>(all_frames - 1) / 2.0;
  const double rate = seconds > 0 ? pairs * static_cast<double>(vertices) / seconds : 0;

  nlohmann::json clip_list = nlohmann::json::array();
  for (size_t i = 0; i < clips.size(); ++i)
    clip_list.push_back({{"name", names[i]}, {"source", clips[i].source}, {"frames", frames[i]}});
  // All outputs after all computing, each atomically.
  OutputSet out(std::vector<std::filesystem::path>(o.inputs.begin(), o.inputs.end()));
  WriteNpyMatrix(out.Stage(o.output), t.normalized, o.float32);
  if (!o.metres.empty()) WriteNpyMatrix(out.Stage(o.metres), t.metres, o.float32);
  if (!o.clips.empty()) out.Write(o.clips, DumpJson(nlohmann::json({{"clips", clip_list}})) + "\n");
  out.Commit();

  nlohmann::json j = {{"frames", all_frames}, {"vertices", vertices}, {"clips", clip_list},
                      {"window_m", window}, {"max_filtered_metres", t.max_metres},
                      {"vertices_from", o.from_glb ? "avatar.glb (skin evaluated)" : "vertices.npy"},
                      {"kernel", TgtKernelName()}, {"threads", threads}, {"seconds", seconds},
                      {"vertex_pair_distances_per_second", rate}, {"output", o.output},
                      {"metres", o.metres.empty() ? nlohmann::json() : nlohmann::json(o.metres)},
                      {"config", StudyConfigJson(config)}};
  if (o.json) {
    PrintJson(j);
  } else if (!o.quiet) {
    std::printf("tgt: %lld frames (%zu clips) x %lld vertices, window m = %d, max filtered %.4f m, "
                "%.3f s, %.3g vertex-pair distances/s (%s, %d threads)\n",
                static_cast<long long>(all_frames), clips.size(), static_cast<long long>(vertices), window,
                t.max_metres, seconds, rate, TgtKernelName(), threads);
  }
  return 0;
}

const CommandRegistrar reg("tgt", "Temporal ground truth from avatar vertices: aligned mean vertex distance, filtered, normalised (.npy)",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->add_option("INPUTS", o->inputs,
                    "Clip folders (their vertices.npy, or avatar.glb with --from-glb) or vertices .npy / .glb files; "
                    "rows and columns are all their frames concatenated in this order")->required();
    o->config.Bind("-m,--window", "evaluation.tgt_window_m");
    sub->add_option("-o,--output", o->output, "Normalised TGT (filtered / its maximum), .npy")->required();
    sub->add_option("--metres", o->metres, "Also write the filtered TGT in metres (strict protocol), .npy");
    sub->add_option("--clips", o->clips, "Also write clips.json: the clips as a clip set (name, source, frames, in matrix order)");
    sub->add_flag("--from-glb", o->from_glb, "Take the vertices of a clip folder from avatar.glb (skin evaluated)");
    sub->add_option("--fps", o->fps, "Frame rate for sampling a .glb (default: clip.json's fps, else 30)")
        ->check(FiniteRange(0, 1e4));
    sub->add_option("--threads", o->threads, "Worker threads (default: all cores, or SBMPD_THREADS)")
        ->check(IntegerRange(0, 1024));
    sub->add_flag("--float32", o->float32, "Write float32 instead of float64");
    sub->add_flag("--json", o->json, "Print a JSON summary");
    sub->add_flag("-q,--quiet", o->quiet, "No progress or summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
