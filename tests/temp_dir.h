// A fresh, empty folder per test under the system temp folder, named after the
// test (rayspace_SUITE_NAME_RANDOM), removed with everything in it at the end.
// Shared by the test folders' helpers.
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace rayspace::test_support {

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string test =
        info == nullptr ? "no_test" : std::string(info->test_suite_name()) + "_" + info->name();
    path_ = std::filesystem::temp_directory_path() /
            ("rayspace_" + test + "_" + std::to_string(std::random_device{}()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace rayspace::test_support
