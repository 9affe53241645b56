// Heatmap PNGs of score matrices, as in the poster's Figure 3: the normalised score in grey
// (darker = more similar) with its thresholded version beside it. Undefined entries are red.
#pragma once

#include <filesystem>
#include <utility>
#include <vector>

#include "core/io/npy.h"

namespace sbmpd {

// The most cells a side a heatmap shows; longer comparisons are pooled down to it (the streaming
// path's min pooling, core/pipeline/streaming.h), so the PNG stays openable for any length.
constexpr int64_t kHeatmapCells = 1024;

struct HeatmapMarks {
  std::vector<std::pair<int64_t, int64_t>> points;  // (row, col) to mark, e.g. chosen cuts
};

// Writes `normalized` (values in [0, 1]) and, beside it, `normalized < threshold` (black =
// similar), each panel scaled up to at least ~400 px; atomically. Marks are drawn as circles.
void WriteHeatmapPng(const std::filesystem::path& path, const MatrixRM& normalized, double threshold,
                     const HeatmapMarks& marks = {});

}  // namespace sbmpd
