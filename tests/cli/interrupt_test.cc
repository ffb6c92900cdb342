// SIGINT / SIGTERM in the middle of a run: the process ends as killed by the
// signal and leaves nothing behind (no temporaries, no partial folders, earlier
// outputs unchanged).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/cli/cli_test_util.h"

namespace rayspace::cli {
namespace {

namespace fs = std::filesystem;

// Starts `rayspace ARGS...` in `cwd`, output to /dev/null.
pid_t Start(const fs::path& cwd, const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (chdir(cwd.c_str()) != 0) _exit(127);
    FILE* null = std::fopen("/dev/null", "w");
    if (null) {
      dup2(fileno(null), 1);
      dup2(fileno(null), 2);
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(RAYSPACE_BINARY));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(RAYSPACE_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

// Waits (polling, bounded) until `ready` holds or the process has ended.
bool WaitFor(pid_t pid, const std::function<bool()>& ready) {
  for (int i = 0; i < 6000; ++i) {  // at most ~10 minutes on a loaded machine
    if (ready()) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

bool HasFileUnder(const fs::path& folder) {
  std::error_code error;
  if (!fs::is_directory(folder, error)) return false;
  for (const auto& entry : fs::recursive_directory_iterator(folder, error)) {
    if (entry.is_regular_file()) return true;
  }
  return false;
}

// Sends `signal` to `pid` once `ready` holds, and expects the process to end
// killed by that signal.
void InterruptWhen(pid_t pid, const std::function<bool()>& ready, int signal) {
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitFor(pid, ready)) << "the run ended before it was interrupted";
  ASSERT_EQ(kill(pid, signal), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), signal);
}

class Interrupt : public ::testing::TestWithParam<int> {};

TEST_P(Interrupt, SynthIntoANewFolderLeavesNothing) {
  testing::TempDir dir;
  const fs::path work = dir / "work";
  fs::create_directories(work);
  testing::WriteFile(work / "keep.txt", "earlier\n");
  const auto before = testing::Snapshot(work);
  const pid_t pid = Start(work, {"synth", "flight", "--frames", "400", "--width", "160", "--height",
                                 "120", "-s", "1", "-q", "-j", "1", "-o", "out/seq"});
  // Interrupt once the run has written its first image (and so holds temporaries
  // and a folder of its own).
  ASSERT_NO_FATAL_FAILURE(InterruptWhen(
      pid, [&] { return HasFileUnder(work / "out/seq/images"); }, GetParam()));
  EXPECT_EQ(testing::Difference(before, testing::Snapshot(work)), "");
}

bool HasTemporaryIn(const fs::path& folder) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    if (entry.path().filename().string().find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// The demo, interrupted while it synthesizes its views into its staging folder
// (out/demo.partial-PID): the folder goes, nothing is left.
TEST_P(Interrupt, DemoLeavesNothing) {
  testing::TempDir dir;
  const fs::path work = dir / "work";
  fs::create_directories(work);
  testing::WriteFile(work / "keep.txt", "earlier\n");
  const auto before = testing::Snapshot(work);
  const pid_t pid =
      Start(work, {"demo", "-o", "out/demo", "--width", "320", "--height", "240", "-q", "-j", "1"});
  ASSERT_NO_FATAL_FAILURE(InterruptWhen(
      pid,
      [&] {
        std::error_code error;
        for (const auto& entry : fs::directory_iterator(work / "out", error)) {
          if (entry.path().filename().string().find(".partial-") != std::string::npos &&
              HasFileUnder(entry.path())) {
            return true;
          }
        }
        return false;
      },
      GetParam()));
  // The demo made out/ for its folder; it may stay (empty), nothing else.
  std::error_code error;
  if (fs::is_directory(work / "out", error)) {
    EXPECT_TRUE(fs::is_empty(work / "out"));
  }
  fs::remove(work / "out", error);
  EXPECT_EQ(testing::Difference(before, testing::Snapshot(work)), "");
}

// Runs `rayspace ARGS...` in `cwd` to its end: true if it exited with 0.
bool RunToEnd(const fs::path& cwd, const std::vector<std::string>& args) {
  const pid_t pid = Start(cwd, args);
  int status = 0;
  return pid > 0 && waitpid(pid, &status, 0) == pid && WIFEXITED(status) &&
         WEXITSTATUS(status) == 0;
}

// In `work`: a 6-view synthetic flight (seq/) and a pushbroom strip over it of
// `height` rows (strip.json).
bool MakeStrip(const fs::path& work, int height) {
  fs::create_directories(work);
  return RunToEnd(work, {"synth", "flight", "--frames", "6", "--width", "160", "--height", "120",
                         "-s", "1", "-q", "-o", "seq"}) &&
         RunToEnd(work, {"layout", "strip", "seq/views.json", "-o", "strip.json", "--height",
                         std::to_string(height), "-q"});
}

// A render interrupted while it writes its strips: the temporaries of the image
// and of --layout-map go, an existing image of that name is kept as it was.
TEST_P(Interrupt, RenderLeavesTheOutputsAsTheyWere) {
  testing::TempDir dir;
  const fs::path work = dir / "work";
  // A tall strip: about a minute on one thread, so the signal comes mid-render.
  ASSERT_TRUE(MakeStrip(work, 2000));
  testing::WriteFile(work / "out.png", "an earlier image\n");
  const auto before = testing::Snapshot(work);
  const pid_t pid = Start(
      work, {"render", "strip.json", "-o", "out.png", "--layout-map", "map.png", "-q", "-j", "1"});
  ASSERT_NO_FATAL_FAILURE(InterruptWhen(
      pid, [&] { return HasTemporaryIn(work); }, GetParam()));
  EXPECT_EQ(testing::Difference(before, testing::Snapshot(work)), "");
}

// A render that fails part-way (a view's PNG is cut short: its header reads,
// its pixels do not, so the failure comes when the render first needs them):
// exit 2 with one line naming the file, earlier outputs kept, nothing new.
TEST(FailedRender, LeavesTheOutputsAsTheyWere) {
  testing::TempDir dir;
  const fs::path work = dir / "work";
  ASSERT_TRUE(MakeStrip(work, 200));
  const fs::path image = work / "seq/images/000002.png";
  const std::string bytes = testing::ReadFile(image);
  testing::WriteFile(image, bytes.substr(0, bytes.size() / 2));
  testing::WriteFile(work / "out.png", "an earlier image\n");
  testing::WriteFile(work / "map.png", "an earlier map\n");
  const auto before = testing::Snapshot(work);
  const testing::Run run =
      testing::Rayspace(work, dir / "logs", "render strip.json -o out.png --layout-map map.png -q");
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_EQ(run.err.rfind("rayspace: error: ", 0), 0u) << run.err;
  EXPECT_NE(run.err.find("000002.png"), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(testing::Difference(before, testing::Snapshot(work)), "");
}

INSTANTIATE_TEST_SUITE_P(Signals, Interrupt, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) {
                           return std::string(info.param == SIGINT ? "SIGINT" : "SIGTERM");
                         });

}  // namespace
}  // namespace rayspace::cli
