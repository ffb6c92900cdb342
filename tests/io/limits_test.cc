// io/ against hostile input: nesting depth, integer ranges, image headers that
// claim huge sizes, error messages that never dump whole values, outputs named
// like existing folders.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "base/error.h"
#include "base/limits.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/png_header.h"

namespace rayspace::io {
namespace {

namespace fs = std::filesystem;

class LimitsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rayspace_limits_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  fs::path dir_;
};

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no InputError)";
}

TEST_F(LimitsTest, DeeplyNestedJsonIsAnInputErrorBeforeParsing) {
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  const fs::path file = Write("deep.json", deep);
  const std::string message = MessageOf([&] { ReadJsonFile(file); });
  EXPECT_NE(message.find("deep.json: nested deeper than 100 levels at byte 101"), std::string::npos)
      << message;
  // Objects count too; brackets inside strings do not.
  std::string objects;
  for (int i = 0; i < 150; ++i) objects += "{\"a\":";
  objects += "1" + std::string(150, '}');
  EXPECT_THROW(ParseJsonText(objects, "o.json"), InputError);
  EXPECT_NO_THROW(ParseJsonText("{\"a\": \"" + std::string(5000, '[') + "\\\"[\"}", "s.json"));
  // The limit itself is accepted.
  const int depth = limits::kMaxNestingDepth;
  EXPECT_NO_THROW(ParseJsonText(std::string(depth, '[') + std::string(depth, ']'), "ok.json"));
}

TEST_F(LimitsTest, IntegersAreRangeCheckedNotTruncated) {
  const nlohmann::json wide = nlohmann::json::parse("4294967456");  // 2^32 + 160
  EXPECT_NE(MessageOf([&] {
              RequireInt(wide, "f: width");
            }).find("f: width: must be in -2147483648..2147483647, got 4294967456"),
            std::string::npos);
  EXPECT_EQ(RequireInt(nlohmann::json(-7), "x"), -7);
  EXPECT_EQ(RequireInt(nlohmann::json(12), "x", 1, 12), 12);
  EXPECT_THROW(RequireInt(nlohmann::json(13), "x", 1, 12), InputError);
  EXPECT_THROW(RequireInt(nlohmann::json::parse("18446744073709551615"), "x", 0, 10), InputError);
  EXPECT_THROW(RequireInt(nlohmann::json(1.5), "x"), InputError);
}

TEST_F(LimitsTest, ErrorMessagesNeverDumpWholeValues) {
  nlohmann::json big = nlohmann::json::array();
  for (int i = 0; i < 10000; ++i) big.push_back(i);
  const std::string message = MessageOf([&] { RequireString(big, "f: name"); });
  EXPECT_EQ(message, "f: name: expected a string, got an array of 10000 entries");
  const std::string long_text(5000, 'x');
  EXPECT_LT(MessageOf([&] { RequireInt(nlohmann::json(long_text), "f: n"); }).size(), 80u);
}

TEST_F(LimitsTest, ImageHeadersClaimingHugeSizesAreRejectedBeforeAllocating) {
  const fs::path huge = Write("huge.png", test_support::PngHeaderOnly(60000, 60000));
  const std::string message = MessageOf([&] { ReadImage(huge); });
  EXPECT_NE(message.find("huge.png: image size 60000x60000 outside the limits"), std::string::npos)
      << message;
  EXPECT_THROW(ReadImageHeader(huge), InputError);
  // A small header of the same form reads as a header (the pixels are missing).
  EXPECT_EQ(ReadImageHeader(Write("small.png", test_support::PngHeaderOnly(3, 2))).width, 3);
  EXPECT_THROW(ReadImage(dir_), InputError);  // a folder
}

TEST_F(LimitsTest, AnOutputNamedLikeAFolderIsAnInputErrorAndTheFolderStays) {
  fs::create_directories(dir_ / "out.png");
  const std::string message = MessageOf([&] { WriteTextFileAtomic(dir_ / "out.png", "x"); });
  EXPECT_NE(message.find("out.png: is a directory"), std::string::npos) << message;
  EXPECT_TRUE(fs::is_directory(dir_ / "out.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace rayspace::io
