#include "core/io/output_set.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

namespace fs = std::filesystem;

size_t FilesIn(const fs::path& d) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(d)) n += e.is_regular_file();
  return n;
}

TEST(OutputSet, NothingAppearsUntilCommitThenEverything) {
  const auto d = FreshTestDir("outset_commit");
  {
    OutputSet out;
    out.Write(d / "a.json", "{}\n");
    const double v[1] = {2.0};
    WriteNpy(out.Stage(d / "m.npy"), {1}, v);
    EXPECT_FALSE(fs::exists(d / "a.json"));
    EXPECT_FALSE(fs::exists(d / "m.npy"));
    out.Commit();
  }
  EXPECT_EQ(ReadFile(d / "a.json"), "{}\n");
  EXPECT_EQ(ReadNpy(d / "m.npy").values, std::vector<double>{2.0});
  EXPECT_EQ(FilesIn(d), 2u);
}

// Regression (issue 12): outputs written earlier in a failing run stayed behind.
TEST(OutputSet, AFailureBeforeCommitLeavesNothing) {
  const auto d = FreshTestDir("outset_fail");
  WriteFileAtomic(d / "old.json", "old\n");
  try {
    OutputSet out;
    out.Write(d / "first.json", "1\n");
    out.Write(d / "old.json", "new\n");
    throw Error("input.csv", "line 3: broken");  // the command fails after writing two outputs
  } catch (const Error&) {
  }
  EXPECT_FALSE(fs::exists(d / "first.json"));
  EXPECT_EQ(ReadFile(d / "old.json"), "old\n");  // the earlier file is untouched
  EXPECT_EQ(FilesIn(d), 1u);                     // and no temporary is left
}

// Regression (issue 12): an output path equal to an input silently overwrote the input.
TEST(OutputSet, RefusesAnOutputThatIsAnInput) {
  const auto d = FreshTestDir("outset_input");
  WriteFileAtomic(d / "in.csv", "x\n");
  fs::create_symlink(d / "in.csv", d / "link.csv");
  OutputSet out({d / "in.csv"});
  for (const fs::path& p : {d / "in.csv", d / "." / "in.csv", d / "link.csv", d / "sub" / ".." / "in.csv"}) {
    try {
      out.Stage(p);
      ADD_FAILURE() << p;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("overwrite an input"), std::string::npos) << e.what();
    }
  }
  out.Stage(d / "out.csv");
  EXPECT_THROW(out.Stage(d / "./out.csv"), Error);  // the same output twice
  EXPECT_THROW(out.Stage(d / "missing_folder" / "x.csv"), Error);
  EXPECT_THROW(out.Stage(d), Error);
  EXPECT_TRUE(SamePath(d / "a" / ".." / "b", d / "b"));
  EXPECT_FALSE(SamePath(d / "a", d / "b"));
}

TEST(OutputSet, CommitNamesAnOutputThatWasNeverWritten) {
  const auto d = FreshTestDir("outset_unwritten");
  OutputSet out;
  out.Write(d / "a.txt", "a");
  out.Stage(d / "b.txt");
  try {
    out.Commit();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("b.txt"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "a.txt"));
}

// Regression (issue 12): a kill during a write left *.tmp-PID-* files that nothing cleaned up.
TEST(OutputSet, StaleTemporariesOfDeadProcessesAreRemoved) {
  const auto d = FreshTestDir("outset_stale");
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);  // a pid that is certainly dead now (and not reused this soon)
  const std::string dead = std::to_string(child);
  WriteFileAtomic(d / ("m.npy.tmp-" + dead + "-0"), "partial");
  WriteFileAtomic(d / ("m.npy.tmp-" + dead + "-3.tmp-" + dead + "-4"), "partial");
  WriteFileAtomic(d / ("mine.tmp-" + std::to_string(::getpid()) + "-0"), "in progress");
  WriteFileAtomic(d / "notes.tmp-abc", "keep");
  WriteFileAtomic(d / ("x.tmp-" + dead + "-1.bak"), "keep");
  EXPECT_EQ(RemoveStaleTemporaries(d), 2);
  EXPECT_EQ(FilesIn(d), 3u);
  // A command staging into the folder cleans it too.
  WriteFileAtomic(d / ("y.tmp-" + dead + "-9"), "partial");
  OutputSet out;
  out.Write(d / "y", "done");
  out.Commit();
  EXPECT_FALSE(fs::exists(d / ("y.tmp-" + dead + "-9")));
  EXPECT_EQ(ReadFile(d / "y"), "done");
}

// A folder output being built (sbmpd synth writes "<out>.tmp-<pid>-<n>/" and renames it) that a
// killed or interrupted run left is removed whole; a folder of a live process, a link to a folder
// and folders not named so are kept.
TEST(OutputSet, StaleTemporaryFoldersOfDeadProcessesAreRemoved) {
  const auto d = FreshTestDir("outset_stale_folder");
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = std::to_string(child);
  fs::create_directories(d / ("capture.tmp-" + dead + "-0") / "keypoints" / "cam00");
  WriteFileAtomic(d / ("capture.tmp-" + dead + "-0") / "keypoints" / "cam00" / "a.json", "{}");
  fs::create_directories(d / ("live.tmp-" + std::to_string(::getpid()) + "-1"));
  fs::create_directories(d / "target");
  fs::create_directory_symlink(d / "target", d / ("link.tmp-" + dead + "-2"));
  EXPECT_EQ(RemoveStaleTemporaries(d), 1);
  EXPECT_FALSE(fs::exists(d / ("capture.tmp-" + dead + "-0")));
  EXPECT_TRUE(fs::is_directory(d / ("live.tmp-" + std::to_string(::getpid()) + "-1")));
  EXPECT_TRUE(fs::is_directory(d / "target"));
  EXPECT_TRUE(fs::is_symlink(d / ("link.tmp-" + dead + "-2")));
}

// Regression (issue 12): an output folder that cannot be created was an uncaught
// filesystem_error (exit 3, no file named).
TEST(OutputSet, EnsureOutputFolderErrorsNameTheFolder) {
  const auto d = FreshTestDir("outset_folder");
  WriteFileAtomic(d / "file", "x");
  try {
    EnsureOutputFolder(d / "file" / "sub");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create the output folder"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EnsureOutputFolder(d / "file"), Error);
  EnsureOutputFolder(d / "new" / "deep");
  EXPECT_TRUE(fs::is_directory(d / "new" / "deep"));
}

}  // namespace
}  // namespace sbmpd
