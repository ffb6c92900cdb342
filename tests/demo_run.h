// The reduced `rayspace demo` that the end-to-end suites measure (160x120 views
// every ~10 m, 4 key views), run once per test suite and removed at its end.
#pragma once

#include <unistd.h>

#include <exception>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apps/demo.h"

namespace rayspace::test_support {

// The reduced configuration, writing into `output`.
inline apps::DemoOptions SmallDemo(const std::filesystem::path& output) {
  apps::DemoOptions options;
  options.output = output;
  options.image_width = 160;
  options.image_height = 120;
  options.frame_spacing = 10;
  options.key_views = 4;
  options.quiet = true;
  return options;
}

// A suite whose tests read one demo run: `Suite` (the deriving fixture) names
// it with `static constexpr const char* kName` and gives its options with
// `static apps::DemoOptions Options(const std::filesystem::path& output)`. The
// run's folder is demo_dir(), its report demo_report(). A run that throws fails every
// test of the suite with its message (gtest would only skip them).
template <typename Suite>
class DemoRunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(
        std::filesystem::temp_directory_path() /
        ("rayspace_" + std::string(Suite::kName) + "_" + std::to_string(::getpid())));
    std::filesystem::remove_all(*dir_);
    try {
      report_ = new nlohmann::json(apps::RunDemo(Suite::Options(*dir_)).report);
    } catch (const std::exception& e) {
      setup_error_ = new std::string(e.what());
    }
  }
  void SetUp() override {
    if (setup_error_ != nullptr) FAIL() << "set-up: " << *setup_error_;
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    std::filesystem::remove_all(*dir_, ignored);
    delete dir_;
    delete report_;
    delete setup_error_;
    dir_ = nullptr;
    report_ = nullptr;
    setup_error_ = nullptr;
  }
  static const std::filesystem::path& demo_dir() { return *dir_; }
  static const nlohmann::json& demo_report() { return *report_; }

 private:
  static inline std::filesystem::path* dir_ = nullptr;
  static inline nlohmann::json* report_ = nullptr;
  static inline std::string* setup_error_ = nullptr;
};

}  // namespace rayspace::test_support
