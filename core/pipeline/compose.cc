#include "core/pipeline/compose.h"

namespace sbmpd {

ComposedPlaylist ComposePlaylist(const ClipSet& set, const std::vector<ClipCut>& cuts,
                                 const std::vector<ScriptStep>& script, const std::string& script_text,
                                 const StudyConfig& config) {
  ComposedPlaylist c;
  c.options.blend_margin_frames = config.matching.blend_margin;
  c.playlist = Compose(set, cuts, script, c.options, script_text);
  c.cost = ComputeMeshingCost(c.playlist, config.matching.cost_per_frame);
  return c;
}

}  // namespace sbmpd
