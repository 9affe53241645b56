// The ground truth and the ROC evaluation (method.md sections 6 and 6b) assembled once: `sbmpd
// tgt` / `sbmpd roc` and the Python module's `tgt` / `auc` resolve the same options here and get
// them back with the result.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/config/study_config.h"
#include "core/evaluation/protocols.h"
#include "core/groundtruth/tgt.h"
#include "core/groundtruth/vertices.h"
#include "core/io/npy.h"

namespace sbmpd {

// Throws sbmpd::Error("<what>: ...") unless every count is >= 0 and they add up to `total`: the
// clip layout of a concatenated skeleton or matrix (clips of 0 frames are allowed).
void CheckClipLayout(const std::vector<int64_t>& frames, int64_t total, const std::string& what);

// The evaluation's blocks of clips of `frames` frames laid end to end (none given: one block of
// `total`). Throws sbmpd::Error("<what>: ...") unless each clip has frames and they add up to `total`.
std::vector<ClipBlock> ClipBlocksOfFrames(const std::vector<int64_t>& frames, int64_t total, const std::string& what);

// The temporal ground truth of clips' vertices concatenated in order (`names` in errors), with
// the config's evaluation.tgt_window_m; `progress` is told the rows done. The clips are consumed
// (freed once concatenated, so the vertices are held once).
TemporalGroundTruth GroundTruth(std::vector<VertexSequence> clips, const std::vector<std::string>& names,
                                const StudyConfig& config, int threads = 0,
                                const std::function<void(int64_t)>& progress = {});

struct Evaluation {
  ProtocolOptions options;  // what the protocols ran with (threshold or strict_m, the band)
  ProtocolReport report;
};
// The protocols of a score against a truth: the poster's, or with `strict` the truth in metres
// below evaluation.strict_m; the off-band protocols leave out |i - j| <= `exclude_band` (< 0:
// TrivialBand of the config's window). Throws sbmpd::Error as EvaluateProtocols does.
Evaluation Evaluate(const MatrixRM& score, const MatrixRM& truth, const std::vector<ClipBlock>& blocks,
                    const StudyConfig& config, bool strict, int64_t exclude_band = -1, bool with_points = true);

}  // namespace sbmpd
