#include "core/io/interrupt.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

#include "core/io/atomic_file.h"
#include "core/io/output_set.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Entries(const fs::path& d) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(d)) out.push_back(e.path().filename().string());
  return out;
}

// Forks a child that installs the handlers and runs `body`, which calls ready() once its
// temporaries are on disk (the parent then sends `sig`); a body that returns waits for the signal.
// Returns the child's wait status.
int InterruptChild(int sig, const std::function<void(const std::function<void()>& ready)>& body) {
  int ready[2];
  EXPECT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(ready[0]);
    RemoveTemporariesOnInterrupt();
    body([&] {
      const char byte = 'r';
      if (::write(ready[1], &byte, 1) != 1) ::_exit(10);
    });
    for (;;) ::pause();  // the signal ends the child
  }
  ::close(ready[1]);
  char byte = 0;
  EXPECT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  EXPECT_EQ(::kill(child, sig), 0);
  int status = 0;
  EXPECT_EQ(::waitpid(child, &status, 0), child);
  return status;
}

// The same for a `write` that leaves temporaries on disk and returns.
int InterruptMidWrite(int sig, const std::function<void()>& write) {
  return InterruptChild(sig, [&](const std::function<void()>& ready) {
    write();
    ready();
  });
}

TEST(Interrupt, CtrlCRemovesAnAtomicFileBeingWrittenAndStillDiesBySigint) {
  const auto d = FreshTestDir("interrupt_atomic");
  const int status = InterruptMidWrite(SIGINT, [&] {
    auto* out = new AtomicFile(d / "big.npy");  // never committed, never destroyed
    out->stream() << std::string(1 << 16, 'x');
    out->stream().flush();
    if (Entries(d).size() != 1) ::_exit(11);  // the temporary is on disk
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_TRUE(Entries(d).empty()) << Entries(d).front();
}

TEST(Interrupt, SigtermRemovesEveryStagedOutputButKeepsCommittedOnesAndOldOutputs) {
  const auto d = FreshTestDir("interrupt_set");
  WriteFileAtomic(d / "old.csv", "kept\n");  // an existing output of an earlier run
  const int status = InterruptMidWrite(SIGTERM, [&] {
    {
      OutputSet done;
      done.Write(d / "done.json", "{}\n");
      done.Commit();
    }
    auto* out = new OutputSet();
    out->Write(d / "a.json", "{}\n");
    std::ofstream(out->Stage(d / "old.csv")) << "half";
    if (Entries(d).size() != 4) ::_exit(11);
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  auto names = Entries(d);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"done.json", "old.csv"}));
  EXPECT_EQ(ReadFile(d / "old.csv"), "kept\n");
}

// Inside a CooperativeInterrupt the first signal only raises the flag: the computation notices,
// unwinds (its staged output removed by the OutputSet's destructor) and ends by the pending signal.
TEST(Interrupt, CooperativeFirstSignalSetsTheFlagAndTheRunEndsByItAfterUnwinding) {
  const auto d = FreshTestDir("interrupt_cooperative");
  const int status = InterruptChild(SIGTERM, [&](const std::function<void()>& ready) {
    const CooperativeInterrupt cooperative;
    {
      OutputSet out;
      out.Write(d / "S.npy", "partial");
      ready();
      while (!InterruptRequested().load()) ::usleep(1000);  // a tile loop checking the flag
      if (Entries(d).size() != 1) ::_exit(11);  // the first signal removed nothing by itself
    }
    if (!Entries(d).empty()) ::_exit(12);  // unwinding removed the staged output
    EndByPendingInterrupt();
    ::_exit(13);  // not reached
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_TRUE(Entries(d).empty());
}

TEST(Interrupt, CommittedAndDestroyedTemporariesLeaveTheRegistry) {
  const auto d = FreshTestDir("interrupt_registry");
  const int before = RegisteredTemporaries();
  {
    AtomicFile a(d / "a.txt");
    OutputSet set;
    set.Stage(d / "b.txt");
    EXPECT_EQ(RegisteredTemporaries(), before + 2);
    a.Commit();
    EXPECT_EQ(RegisteredTemporaries(), before + 1);
  }
  EXPECT_EQ(RegisteredTemporaries(), before);
}

}  // namespace
}  // namespace sbmpd
