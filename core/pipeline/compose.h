// Composition (method.md section 7) assembled once: `sbmpd compose`, `sbmpd library compose`, the
// on-set check and the Python module's `compose` all make the playlist and its meshing cost here,
// with the options the config resolves to.
#pragma once

#include <string>
#include <vector>

#include "core/config/study_config.h"
#include "core/matching/clip_set.h"
#include "core/matching/composition.h"
#include "core/matching/match_points.h"
#include "core/matching/playlist.h"

namespace sbmpd {

struct ComposedPlaylist {
  ComposeOptions options;  // what the composition ran with (matching.blend_margin)
  Playlist playlist;
  MeshingCost cost;        // at matching.cost_per_frame
};

// The cheapest playlist satisfying `script` (`script_text` names it in errors) over the clip set's
// cuts. Throws sbmpd::Error as Compose does (no path, unknown step, ...).
ComposedPlaylist ComposePlaylist(const ClipSet& set, const std::vector<ClipCut>& cuts,
                                 const std::vector<ScriptStep>& script, const std::string& script_text,
                                 const StudyConfig& config);

}  // namespace sbmpd
