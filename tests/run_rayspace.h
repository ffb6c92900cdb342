// RunRayspace: the rayspace binary (RAYSPACE_BINARY, defined for every test
// folder) run with `args` (a shell fragment: quote paths), stdin from /dev/null
// unless `args` redirects it, stdout and stderr to files in `logs`; in `cwd` if
// given. Shared by the test
// folders.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rayspace::test_support {

struct RayspaceRun {
  int code = -1;  // exit code, or 128 + signal
  std::string out, err;
};

inline std::string ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

inline RayspaceRun RunRayspace(const std::string& args, const std::filesystem::path& logs,
                               const std::filesystem::path& cwd = {}) {
  std::filesystem::create_directories(logs);
  const std::filesystem::path out = logs / "stdout", err = logs / "stderr";
  // stdin from /dev/null unless `args` redirects it (the later redirection wins).
  const std::string command = (cwd.empty() ? "" : "cd '" + cwd.string() + "' && ") + "'" +
                              RAYSPACE_BINARY + "' < /dev/null " + args + " > '" + out.string() +
                              "' 2> '" + err.string() + "'";
  const int status = std::system(command.c_str());
  RayspaceRun run;
  if (WIFEXITED(status)) run.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) run.code = 128 + WTERMSIG(status);
  run.out = ReadWholeFile(out);
  run.err = ReadWholeFile(err);
  return run;
}

}  // namespace rayspace::test_support
