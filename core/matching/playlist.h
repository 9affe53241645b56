// A playlist: the composed output as clip frame ranges joined by cuts (method.md section 7), and
// the meshing cost it implies. Formats: docs/formats.md "Playlist" (JSON, and an EDL-style CSV).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/matching/clip_set.h"

namespace sbmpd {

// One entry plays frames first..last (inclusive, 0-based rows of the clip's skeleton CSV).
// How it is entered: "start" (the first entry), "continue" (the previous entry's clip goes on at
// last + 1: a step boundary, not a cut) or "cut" (the previous entry ended at frame cut_from of
// its clip; this one starts at cut_to + 1 = first, at cost cut_cost).
// Blend margins, in frames, are what the crossfade over a cut needs besides the played frames:
// blend_in frames before `first` (first - blend_in .. first - 1) and blend_out after `last`.
struct PlaylistEntry {
  std::string step;  // the script step this entry belongs to
  std::string clip;
  int64_t first = 0, last = 0;
  std::string transition = "start";  // "start" | "continue" | "cut"
  int64_t cut_from = -1, cut_to = -1;
  double cut_cost = 0;
  int64_t blend_in = 0, blend_out = 0;
  int64_t frames() const { return last - first + 1; }
  bool operator==(const PlaylistEntry& o) const;
};

struct PlaylistClip {
  std::string name;
  int64_t frames = 0;  // all captured frames of the clip
  bool operator==(const PlaylistClip& o) const { return name == o.name && frames == o.frames; }
};

struct Playlist {
  double fps = 30.0;
  int64_t blend_margin_frames = 0;
  std::string script;                // the script it satisfies, as given
  std::vector<PlaylistClip> clips;   // every clip of the clip set (for the meshing cost)
  std::vector<PlaylistEntry> entries;
  int64_t TotalFrames() const;       // output length (played frames)
  double TotalCutCost() const;
  int64_t Cuts() const;
  bool operator==(const Playlist& o) const;
};

// JSON (round trip exact: numbers are written with 17 significant digits).
std::string PlaylistJson(const Playlist& playlist);
Playlist ParsePlaylistJson(const std::string& text, const std::string& source_name);
Playlist ReadPlaylistJson(const std::filesystem::path& path);
// EDL-style CSV: one row per entry with its place on the output timeline (record_in/out).
std::string PlaylistCsv(const Playlist& playlist);

// Meshing cost (method.md section 7): per clip, the frames to mesh are the union of every entry's
// range widened by its blend margins (clamped to the clip); against all captured frames.
struct MeshingCostClip {
  std::string name;
  int64_t captured = 0, meshed = 0;
  std::vector<FrameRange> ranges;  // merged, sorted
};
struct MeshingCost {
  int64_t captured_frames = 0, meshed_frames = 0, output_frames = 0;
  double cost_per_frame = 1.0;
  double captured_cost = 0, meshed_cost = 0;
  double ratio = 0;  // captured / meshed (how many times cheaper); 0 when nothing is meshed
  std::vector<MeshingCostClip> clips;
};
// Throws sbmpd::Error when an entry names a clip the playlist does not list or leaves its clip.
MeshingCost ComputeMeshingCost(const Playlist& playlist, double cost_per_frame);
std::string MeshingCostJson(const MeshingCost& cost);

}  // namespace sbmpd
