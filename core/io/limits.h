// The documented limits on what sbmpd reads (docs/limits.md): every reader checks sizes against
// these, and against the file's real size, before it allocates, so a hostile or corrupt file ends
// in a one-line error instead of a crash, a hang or an out-of-memory kill.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sbmpd {

// Text inputs (skeleton CSV, TRC, calibration TOML, clip set, playlist, script, keypoint models):
// at most 256 MiB (a 25-joint skeleton CSV of ~350 000 frames).
constexpr int64_t kMaxTextFileBytes = int64_t{256} << 20;
// One OpenPose JSON file (one camera, one frame): at most 16 MiB (~20 000 people).
constexpr int64_t kMaxKeypointFileBytes = int64_t{16} << 20;
// Binary inputs (.npy matrices and vertices, .glb avatars): at most 16 GiB.
constexpr int64_t kMaxBinaryFileBytes = int64_t{16} << 30;
// Anything that is not a regular file (a pipe, /dev/zero, a terminal) is read up to this many
// bytes at most, whatever the reader's own limit (an endless stream must end in an error).
constexpr int64_t kMaxStreamBytes = int64_t{64} << 20;
// A FIFO given as an input is waited on for at most this long for a writer (then an error): a
// config read from `mkfifo c.toml` before its writer opened it read as empty, i.e. the defaults.
constexpr int kFifoWriterWaitSeconds = 60;
// A .npy header (the Python dict after the magic): at most 1 MiB (numpy writes < 1 KiB).
constexpr int64_t kMaxNpyHeaderBytes = int64_t{1} << 20;
// Dimensions of a .npy array: at most 32.
constexpr int kMaxNpyDimensions = 32;
// A frame count, frame index or frame offset anywhere (clip, playlist entry, blend margin, glb
// frames): at most 2^31 - 1 (2.27 years at 30 fps), so sums of them never overflow.
constexpr int64_t kMaxFrames = (int64_t{1} << 31) - 1;
// A distance matrix (frames x frames doubles) is at most 2^30 cells (8 GiB, 32 768 frames
// square); a clip pair beyond that is refused before anything is allocated.
constexpr int64_t kMaxMatrixCells = int64_t{1} << 30;
// Skinned avatar output (frames x vertices x 3 floats): at most 2^32 floats (16 GiB).
constexpr int64_t kMaxVertexFloats = int64_t{1} << 32;
// The temporal filter's half-width m (method.md section 5) the filter itself accepts: 0 .. 1000
// (the study config narrows it to 0 .. 100 for every command, core/config/study_config.cc).
constexpr int kMaxTemporalWindowM = 1000;
// A skeleton coordinate (world metres: skeleton CSV, TRC, arrays given to the Python module): at
// most 1e4 in size. A capture volume is metres across; beyond this a value is a unit or file
// error, and its squares and sums would lose all precision (1e300 made every distance inf).
constexpr double kMaxCoordinateM = 1e4;
// Steps in one composition script: at most 10 000; a step's text at most 4 096 characters.
constexpr int64_t kMaxScriptSteps = 10000;
constexpr int64_t kMaxScriptStepChars = 4096;
// Extra columns after the 75 joint columns of a skeleton CSV: at most 1 000.
constexpr int64_t kMaxExtraColumns = 1000;
// One line of a skeleton CSV (the header with its extras included): at most 1 MiB.
constexpr size_t kMaxSkeletonLineBytes = size_t{1} << 20;
// Markers in a TRC file: at most 10 000.
constexpr int64_t kMaxTrcMarkers = 10000;
// Camera image size: 1 .. 100 000 pixels a side.
constexpr int kMaxImageSidePx = 100000;
// A calibration's Rodrigues rotation vector: at most 1 000 rad long (writers give <= pi).
constexpr double kMaxRodriguesNorm = 1000.0;

}  // namespace sbmpd
