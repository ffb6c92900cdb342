// Helpers shared by the calib tests: a fresh temporary folder per test.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

// EXPECT_CONTAINS(text, part): `part` occurs in `text`.
#define EXPECT_CONTAINS(text, part)                                               \
  do {                                                                            \
    const std::string contains_text_ = (text);                                    \
    EXPECT_NE(contains_text_.find(part), std::string::npos)                       \
        << "expected to contain: " << (part) << "\n  actual: " << contains_text_; \
  } while (false)

namespace rayspace::calib::testing {

// A folder under the system temp dir, unique per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("rayspace_calib_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(std::random_device{}()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A random rotation (fixed seed by the caller's generator).
inline Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

}  // namespace rayspace::calib::testing
