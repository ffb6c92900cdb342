// Running the rayspace binary in a test folder, and byte-for-byte snapshots of a
// folder tree (to prove that a failed command touched nothing).
#pragma once

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/temp_dir.h"

namespace rayspace::cli::testing {

namespace fs = std::filesystem;

inline std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

inline void WriteFile(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

using test_support::TempDir;

struct Run {
  int code = -1;  // exit code, or 128 + signal
  std::string out, err;
};

// Runs `rayspace ARGS` with `cwd` as working folder; stdout and stderr go to
// files in `logs` (outside the folder under test).
inline Run Rayspace(const fs::path& cwd, const fs::path& logs, const std::string& args) {
  fs::create_directories(logs);
  const std::string command = "cd '" + cwd.string() + "' && '" + RAYSPACE_BINARY + "' " + args +
                              " > '" + (logs / "stdout").string() + "' 2> '" +
                              (logs / "stderr").string() + "' < /dev/null";
  const int status = std::system(command.c_str());
  Run run;
  if (WIFEXITED(status)) run.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) run.code = 128 + WTERMSIG(status);
  run.out = ReadFile(logs / "stdout");
  run.err = ReadFile(logs / "stderr");
  return run;
}

// Every file (with its bytes) and folder under `root`, by relative path.
inline std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> entries;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string name = fs::relative(entry.path(), root).generic_string();
    entries[name] = entry.is_directory() ? std::string("<folder>") : ReadFile(entry.path());
  }
  return entries;
}

// What differs between two snapshots, for a failure message.
inline std::string Difference(const std::map<std::string, std::string>& before,
                              const std::map<std::string, std::string>& after) {
  std::string text;
  for (const auto& [name, bytes] : after) {
    const auto it = before.find(name);
    if (it == before.end())
      text += " new:" + name;
    else if (it->second != bytes)
      text += " changed:" + name;
  }
  for (const auto& [name, bytes] : before) {
    if (!after.count(name)) text += " removed:" + name;
  }
  return text;
}

inline int LineCount(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace rayspace::cli::testing
