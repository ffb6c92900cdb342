// The `rayspace` executable loads librayspace.so (and through it OpenCV, OpenImageIO,
// Ceres, Embree) only when a command runs, not for --version or --help (cli/library.h).
// Which shared objects a process maps is read from the dynamic loader's own log
// (glibc's LD_DEBUG=libs), so this checks the structure, not a timing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct LoaderRun {
  int exit_code = -1;
  std::string loader_log;  // stderr: the loader's log and the program's own
};

LoaderRun RunWithLoaderLog(const std::string& arguments) {
  const fs::path log =
      fs::temp_directory_path() / ("rayspace_cli_library_" + std::to_string(::getpid()) + ".txt");
  const std::string command = std::string("LD_DEBUG=libs '") + RAYSPACE_BINARY + "' " + arguments +
                              " > /dev/null 2> '" + log.string() + "'";
  const int status = std::system(command.c_str());
  LoaderRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  run.loader_log = text.str();
  fs::remove(log);
  return run;
}

// True if the loader ran the initialisers of a shared object whose path contains
// `library` ("calling init: PATH" lines).
bool Loads(const LoaderRun& run, const std::string& library) {
  std::istringstream lines(run.loader_log);
  for (std::string line; std::getline(lines, line);) {
    const size_t init = line.find("calling init: ");
    if (init != std::string::npos && line.find(library, init) != std::string::npos) return true;
  }
  return false;
}

TEST(CliLibrary, VersionAndHelpDoNotLoadTheLibraries) {
  // The loader logs what it initialises: the check below can see a library.
  ASSERT_TRUE(Loads(RunWithLoaderLog("--version"), "libc.so"));
  for (const std::string arguments :
       {"--version", "--help", "render --help", "calib path flight --help"}) {
    const LoaderRun run = RunWithLoaderLog(arguments);
    EXPECT_EQ(run.exit_code, 0) << arguments;
    EXPECT_FALSE(Loads(run, "librayspace.so")) << arguments;
    EXPECT_FALSE(Loads(run, "libOpenImageIO")) << arguments;
    EXPECT_FALSE(Loads(run, "libopencv_core")) << arguments;
  }
}

TEST(CliLibrary, AUsageErrorDoesNotLoadTheLibraries) {
  const LoaderRun run = RunWithLoaderLog("render --no-such-option");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_FALSE(Loads(run, "librayspace.so"));
}

TEST(CliLibrary, ACommandLoadsTheLibraryFromTheExecutablesFolder) {
  const std::string example = std::string(RAYSPACE_SOURCE_DIR) + "/examples/glc/pinhole.json";
  const LoaderRun run = RunWithLoaderLog("glc classify '" + example + "'");
  EXPECT_EQ(run.exit_code, 0);
  const std::string library =
      (fs::canonical(RAYSPACE_BINARY).parent_path() / "librayspace.so").string();
  EXPECT_TRUE(Loads(run, library)) << run.loader_log.substr(0, 2000);
  EXPECT_TRUE(Loads(run, "libOpenImageIO"));
}

}  // namespace
