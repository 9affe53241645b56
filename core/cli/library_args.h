// Pieces of `sbmpd library` shared by core/cli/library.cc and core/cli/library_tasks.cc.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/io/output_set.h"
#include "core/matching/clip_set.h"

namespace sbmpd::cli {

// "walk=41:149" -> label walk, frames 41..149 (0-based, inclusive); sbmpd::Error naming --label.
void ParseLabel(const std::string& text, std::map<std::string, std::vector<FrameRange>>* labels);

// Registers the library file and SQLite's -wal and -shm files beside it as inputs of `out`, so no
// output of a library command can overwrite them.
void AddLibraryFileInputs(OutputSet& out, const std::string& library_path);

// Keeps freed matrices in the process (glibc's defaults return and re-fault them; docs/library.md).
void KeepFreedMatrices();

// Adds `match` and `merge` (core/cli/library_tasks.cc) to `sbmpd library`; the returned function
// runs the one that was parsed (its exit status), or returns nothing when neither was.
std::function<std::optional<int>()> AddLibraryTaskCommands(CLI::App* library);

}  // namespace sbmpd::cli
