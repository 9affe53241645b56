// The clip-set search of `sbmpd graph`, `loops` and `compose` on the streaming path
// (docs/streaming.md "Clip sets"): the set's clips laid end to end and compared with
// StreamCompare, the clips' frame counts as the layout. Every block [clip p] x [clip q] is then
// filtered and searched on its own and normalised by the maximum over all blocks, as
// FindCutsInClipSet does one clip pair at a time, so the cuts are the same to the last bit; but
// no clip pair's matrix is ever held, memory stays within the budget whatever the clips' lengths,
// and long work shows progress and stops on Ctrl-C (StreamingOptions::cancel).
#pragma once

#include "core/config/study_config.h"
#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"
#include "core/matching/motion_graph.h"
#include "core/pipeline/streaming.h"

namespace sbmpd {

// FindCutsInClipSet(set, ToCutSearchOptions(config)), streamed (the set read with its
// skeletons). `options.compact_cuts` is ignored: the cuts come back as ClipCuts. `stats`, when
// given, receives the run's tile statistics. Throws sbmpd::Error as StreamCompare does (the
// budget, an interrupt) and when the clips' total is over kMaxFrames (docs/limits.md).
// `resolved`, when given, receives the options the search resolved from the config.
CutSearchResult StreamCutsInClipSet(const ClipSet& set, const StudyConfig& config, const StreamingOptions& options,
                                    StreamingStats* stats = nullptr, CutSearchOptions* resolved = nullptr);

// The motion graph of `sbmpd graph` and `sbmpd.graph` (method.md section 7): the streamed
// clip-set search, and the pruned graph over its cuts with the options it resolved.
MotionGraph StreamMotionGraph(const ClipSet& set, const StudyConfig& config, const StreamingOptions& options);

}  // namespace sbmpd
