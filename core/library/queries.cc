#include "core/library/queries.h"

#include "core/io/error.h"
#include "core/pipeline/compose.h"
#include "core/pipeline/options.h"

namespace sbmpd {

LibraryRead ReadLibraryCuts(const std::filesystem::path& library_path, const StudyConfig& config) {
  const TakeLibrary library(library_path, /*writable=*/false);
  LibraryRead l;
  l.config = WithSimilarity(config, library.Similarity());
  const CutSearchOptions options = ToCutSearchOptions(l.config);
  l.snapshot = library.Read(options, /*verify_checksums=*/true);
  if (l.snapshot.takes.empty()) throw Error(library_path.string(), "holds no takes (add some with `sbmpd library add`)");
  l.found = TakeLibraryCuts(l.snapshot, options);
  l.set = LibraryClipSet(l.snapshot);
  return l;
}

TakeCuts CutsOfTake(const std::vector<ClipCut>& cuts, int index) {
  TakeCuts t;
  for (const ClipCut& c : cuts) {
    if (c.from_clip == index && c.to_clip == index) t.within.push_back(c);
    else if (c.to_clip == index) t.into.push_back(c);
    else if (c.from_clip == index) t.out_of.push_back(c);
  }
  return t;
}

OnSetCheck CheckOnSet(const std::filesystem::path& library_path, const std::string& take,
                      const std::vector<ScriptStep>& script, const std::string& script_text,
                      const StudyConfig& config) {
  // The library as it now stands, read back (another add may have landed).
  const TakeLibrary library(library_path, /*writable=*/false);
  const CutSearchOptions options = ToCutSearchOptions(config);
  // Only the blocks the check can use: the new take's (its cuts into and out of every take) and
  // those among the takes a step names (a playlist plays only the steps' frames).
  auto in_script = [&](const LibraryTake& k) {
    for (const ScriptStep& s : script)
      if (k.name == s.name || k.labels.count(s.name)) return true;
    return false;
  };
  const TakeLibrary::BlockFilter keep = [&](const LibraryTake& from, const LibraryTake& to) {
    return from.name == take || to.name == take || (in_script(from) && in_script(to));
  };
  OnSetCheck check;
  check.snapshot = library.Read(options, /*verify_checksums=*/true, keep);
  check.found = TakeLibraryCuts(check.snapshot, options);
  for (size_t k = 0; k < check.snapshot.takes.size(); ++k)
    if (check.snapshot.takes[k].name == take) check.take_index = static_cast<int>(k);
  if (check.take_index < 0) throw Error(library_path.string(), "take '" + take + "' vanished after it was added");
  check.cuts = CutsOfTake(check.found.cuts, check.take_index);
  try {
    check.composed = ComposePlaylist(LibraryClipSet(check.snapshot), check.found.cuts, script, script_text, config);
  } catch (const Error& e) {
    check.failure = e.what();
  }
  return check;
}

}  // namespace sbmpd
