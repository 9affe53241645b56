#include "core/evaluation/protocols.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/json_file.h"

namespace sbmpd {

std::vector<ClipBlock> SingleBlock(int64_t n) { return {ClipBlock{"all", 0, n}}; }

double BlockMax(const MatrixRM& m, const ClipBlock& rows, const ClipBlock& cols) {
  double mx = 0;
  for (int64_t i = rows.begin; i < rows.end; ++i) {
    for (int64_t j = cols.begin; j < cols.end; ++j) {
      const double v = m(i, j);
      if (std::isfinite(v) && v > mx) mx = v;
    }
  }
  return mx;
}

void CollectPairs(const MatrixRM& score, const MatrixRM& truth, const ClipBlock& rows, const ClipBlock& cols,
                  bool same_block, bool off_band, double score_scale, double truth_scale,
                  const ProtocolOptions& options, RocSamples* out) {
  const double ss = score_scale > 0 ? score_scale : 1.0;
  const double ts = truth_scale > 0 ? truth_scale : 1.0;
  const double cut = options.truth_is_metres ? options.strict_m : options.threshold;
  for (int64_t i = rows.begin; i < rows.end; ++i) {
    const int64_t j0 = same_block ? i + 1 : cols.begin;
    for (int64_t j = j0; j < cols.end; ++j) {
      if (same_block && off_band && j - i <= options.exclude_band) {
        out->excluded++;
        continue;
      }
      const double s = score(i, j), t = truth(i, j);
      if (!std::isfinite(s) || !std::isfinite(t)) {
        out->undefined++;
        continue;
      }
      out->Add(s / ss, t / ts < cut);
    }
  }
}

namespace {

void Finish(const std::string& name, ProtocolRoc* p, const ProtocolOptions& o, bool pooled, bool with_points) {
  p->roc = ComputeRoc(p->samples, with_points);
  if (pooled && (p->roc.positives == 0 || p->roc.negatives == 0)) {
    std::ostringstream msg;
    msg << "no " << (p->roc.positives == 0 ? "similar" : "dissimilar") << " pairs (truth "
        << (o.truth_is_metres ? "in metres < " : "normalised < ")
        << (o.truth_is_metres ? o.strict_m : o.threshold) << ") among " << p->samples.size()
        << " defined pairs: the ROC needs both classes";
    throw Error(name, msg.str());
  }
  RocSamples counts_only;
  counts_only.undefined = p->samples.undefined;
  counts_only.excluded = p->samples.excluded;
  p->samples = std::move(counts_only);
}

}  // namespace

ProtocolReport EvaluateProtocols(const MatrixRM& score, const MatrixRM& truth, const std::vector<ClipBlock>& blocks,
                                 const ProtocolOptions& options, bool with_points) {
  if (score.rows() != truth.rows() || score.cols() != truth.cols()) {
    throw Error("shapes differ", "score is " + std::to_string(score.rows()) + " x " + std::to_string(score.cols()) +
                                     ", truth is " + std::to_string(truth.rows()) + " x " +
                                     std::to_string(truth.cols()));
  }
  if (score.rows() != score.cols()) {
    throw Error("score", "must be square (frames x frames), got " + std::to_string(score.rows()) + " x " +
                             std::to_string(score.cols()));
  }
  if (blocks.empty() || blocks.back().end != score.rows()) {
    throw Error("clip blocks", "cover " + std::to_string(blocks.empty() ? 0 : blocks.back().end) +
                                   " frames but the matrices have " + std::to_string(score.rows()));
  }
  ProtocolReport r;
  const ClipBlock all{"all", 0, score.rows()};
  const double score_max = BlockMax(score, all, all);
  const double truth_max = options.truth_is_metres ? 1.0 : BlockMax(truth, all, all);
  CollectPairs(score, truth, all, all, true, false, score_max, truth_max, options, &r.all_pairs.samples);
  for (const ClipBlock& b : blocks) {
    r.clip_order.push_back(b.name);
    // Strict protocol: the truth is absolute (metres), so the score keeps one scale for every
    // clip too (the global maximum); per-block scales would mix incomparable thresholds in the pool.
    const double sm = options.truth_is_metres ? score_max : BlockMax(score, b, b);
    const double tm = options.truth_is_metres ? 1.0 : BlockMax(truth, b, b);
    ProtocolRoc& one = r.per_clip[b.name];
    ProtocolRoc& one_off = r.per_clip_off_band[b.name];
    CollectPairs(score, truth, b, b, true, false, sm, tm, options, &one.samples);
    CollectPairs(score, truth, b, b, true, true, sm, tm, options, &one_off.samples);
    r.self_similarity.samples.Append(one.samples);
    r.self_similarity_off_band.samples.Append(one_off.samples);
    Finish(b.name, &one, options, false, with_points);
    Finish(b.name, &one_off, options, false, with_points);
  }
  Finish("all_pairs", &r.all_pairs, options, true, with_points);
  Finish("self_similarity", &r.self_similarity, options, true, with_points);
  // Off the band a set of short clips may hold no similar pair at all: NaN, not an error.
  Finish("self_similarity_off_band", &r.self_similarity_off_band, options, false, with_points);
  return r;
}

}  // namespace sbmpd
