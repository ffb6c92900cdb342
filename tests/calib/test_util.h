// Helpers shared by the calib tests: a fresh temporary folder per test.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "tests/temp_dir.h"

// EXPECT_CONTAINS(text, part): `part` occurs in `text`.
#define EXPECT_CONTAINS(text, part)                                               \
  do {                                                                            \
    const std::string contains_text_ = (text);                                    \
    EXPECT_NE(contains_text_.find(part), std::string::npos)                       \
        << "expected to contain: " << (part) << "\n  actual: " << contains_text_; \
  } while (false)

namespace rayspace::calib::testing {

using test_support::TempDir;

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
