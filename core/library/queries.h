// What the library's commands ask of a take library, assembled once (the CLI only parses, calls
// and prints): its cuts under a config's thresholds, and the on-set check of a new take.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/config/study_config.h"
#include "core/library/library.h"
#include "core/matching/clip_set.h"
#include "core/matching/composition.h"
#include "core/matching/match_points.h"
#include "core/matching/playlist.h"
#include "core/pipeline/compose.h"

namespace sbmpd {

// A library read under `config`'s thresholds with the library's own similarity section: the
// resolved config, the snapshot, the cuts and the takes as a clip set (library order).
struct LibraryRead {
  StudyConfig config;
  LibrarySnapshot snapshot;
  CutSearchResult found;
  ClipSet set;
};
// Throws sbmpd::Error naming the library when it cannot be read or holds no takes.
LibraryRead ReadLibraryCuts(const std::filesystem::path& library, const StudyConfig& config);

// The cuts touching take `index` of a cut list.
struct TakeCuts {
  std::vector<ClipCut> into, out_of, within;  // from another take, to another take, inside it
};
TakeCuts CutsOfTake(const std::vector<ClipCut>& cuts, int index);

// The on-set check of take `take` just added (docs/library.md): the library as it now stands,
// read back with only the blocks the check can use (the take's own, and those among the takes a
// script step names), its cuts, and whether `script` can be composed now.
struct OnSetCheck {
  LibrarySnapshot snapshot;
  CutSearchResult found;
  int take_index = -1;       // the take's place in snapshot.takes
  TakeCuts cuts;
  std::string failure;       // why the script cannot be composed ("" when it can)
  ComposedPlaylist composed; // the cheapest playlist when it can, its options and meshing cost
  bool composable() const { return failure.empty(); }
};
// Throws sbmpd::Error naming the library when it cannot be read or the take is not in it.
OnSetCheck CheckOnSet(const std::filesystem::path& library, const std::string& take,
                      const std::vector<ScriptStep>& script, const std::string& script_text,
                      const StudyConfig& config);

}  // namespace sbmpd
