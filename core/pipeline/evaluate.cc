#include "core/pipeline/evaluate.h"

#include "core/io/error.h"
#include "core/pipeline/options.h"

namespace sbmpd {

void CheckClipLayout(const std::vector<int64_t>& frames, int64_t total, const std::string& what) {
  int64_t sum = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (frames[k] < 0 || frames[k] > total)
      throw Error(what, "clip " + std::to_string(k) + " has " + std::to_string(frames[k]) + " frames");
    sum += frames[k];  // each <= total: no overflow before the check below fails
    if (sum > total) break;
  }
  if (sum != total)
    throw Error(what, "the clips hold " + std::to_string(sum) + " frames but the matrix has " + std::to_string(total) +
                          " rows");
}

std::vector<ClipBlock> ClipBlocksOfFrames(const std::vector<int64_t>& frames, int64_t total, const std::string& what) {
  if (frames.empty()) return SingleBlock(total);
  CheckClipLayout(frames, total, what);
  std::vector<ClipBlock> blocks;
  int64_t begin = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (frames[k] == 0) throw Error(what, "clip " + std::to_string(k) + " has no frames");
    blocks.push_back({"clip" + std::to_string(k), begin, begin + frames[k]});
    begin += frames[k];
  }
  return blocks;
}

TemporalGroundTruth GroundTruth(std::vector<VertexSequence> clips, const std::vector<std::string>& names,
                                const StudyConfig& config, int threads, const std::function<void(int64_t)>& progress) {
  std::vector<int64_t> frames;
  for (const VertexSequence& c : clips) frames.push_back(c.frames);
  const VertexSequence all = Concatenate(clips, names);
  clips.clear();
  clips.shrink_to_fit();
  return ComputeTgt(all, frames, config.evaluation.tgt_window_m, threads, progress);
}

Evaluation Evaluate(const MatrixRM& score, const MatrixRM& truth, const std::vector<ClipBlock>& blocks,
                    const StudyConfig& config, bool strict, int64_t exclude_band, bool with_points) {
  Evaluation e;
  e.options = ToProtocolOptions(config, strict, exclude_band);
  e.report = EvaluateProtocols(score, truth, blocks, e.options, with_points);
  return e;
}

}  // namespace sbmpd
