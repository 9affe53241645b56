// SHA-256 (FIPS 180-4) of files and byte strings, for the take library's checksums of skeleton
// CSVs (docs/library.md), computed by Nettle (Debian's nettle-dev).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/io/limits.h"

namespace sbmpd {

// The SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(const std::string& bytes);

// The SHA-256 of a file's contents, at most `max_bytes` (a stream, e.g. /dev/zero, at most
// kMaxStreamBytes); throws sbmpd::Error naming the path when it cannot be read or is larger.
std::string Sha256FileHex(const std::filesystem::path& path, int64_t max_bytes = kMaxTextFileBytes);

}  // namespace sbmpd
