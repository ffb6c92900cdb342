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

#include "tests/run_rayspace.h"
#include "tests/temp_dir.h"

namespace rayspace::cli::testing {

namespace fs = std::filesystem;

inline std::string ReadFile(const fs::path& path) { return test_support::ReadWholeFile(path); }

inline void WriteFile(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

using test_support::TempDir;

using Run = test_support::RayspaceRun;

// Runs `rayspace ARGS` with `cwd` as working folder; stdout and stderr go to
// files in `logs` (outside the folder under test).
inline Run Rayspace(const fs::path& cwd, const fs::path& logs, const std::string& args) {
  return test_support::RunRayspace(args, logs, cwd);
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
