// io/: atomic writes leave nothing behind on failure; images round-trip through
// OpenImageIO; JSON errors name the file and the field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include <OpenImageIO/imageio.h>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::io {
namespace {

namespace fs = std::filesystem;

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rayspace_io_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  size_t FileCount() const {
    return static_cast<size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(IoTest, FailedAtomicWriteKeepsTheOldFileAndLeavesNoTemporary) {
  const fs::path target = dir_ / "keep.txt";
  WriteTextFileAtomic(target, "original");
  EXPECT_THROW(WriteFileAtomic(target,
                               [](const fs::path& temporary) {
                                 std::ofstream(temporary) << "half";
                                 throw InputError("simulated failure");
                               }),
               InputError);
  std::ifstream in(target);
  std::string contents;
  std::getline(in, contents);
  EXPECT_EQ(contents, "original");
  EXPECT_EQ(FileCount(), 1u);
}

TEST_F(IoTest, ImagesRoundTripInEveryWrittenFormat) {
  cv::Mat image(7, 5, CV_32FC3);
  cv::randu(image, 0.0, 1.0);
  struct Case {
    const char* name;
    PixelType type;
    double tolerance;  // quantisation step of the file's pixel type
  };
  for (const Case& c :
       {Case{"a.png", PixelType::kUint8, 0.5 / 255 + 1e-6},
        Case{"b.png", PixelType::kUint16, 0.5 / 65535 + 1e-6},
        Case{"c.tif", PixelType::kUint16, 0.5 / 65535 + 1e-6},
        Case{"d.exr", PixelType::kHalf, 1e-3}, Case{"e.exr", PixelType::kFloat, 0.0}}) {
    WriteImage(dir_ / c.name, image, c.type);
    const cv::Mat back = ReadImage(dir_ / c.name, PixelType::kFloat);
    ASSERT_EQ(back.size(), image.size()) << c.name;
    ASSERT_EQ(back.channels(), 3) << c.name;
    EXPECT_LE(cv::norm(back, image, cv::NORM_INF), c.tolerance) << c.name;
    const ImageHeader header = ReadImageHeader(dir_ / c.name);
    EXPECT_EQ(header.width, 5);
    EXPECT_EQ(header.height, 7);
  }
  EXPECT_EQ(FileCount(), 5u);  // no temporaries left
}

TEST_F(IoTest, FilesCarryNoTimeOfWriting) {
  // Same inputs, same output bytes: OpenImageIO would stamp the time of writing
  // into EXR and TIFF headers ("DateTime"); rayspace writes it empty.
  cv::Mat image(3, 3, CV_32FC1, cv::Scalar(0.25));
  for (const char* name : {"x.exr", "x.tif"}) {
    WriteImage(dir_ / name, image, PixelType::kFloat);
    auto input = OIIO::ImageInput::open((dir_ / name).string());
    ASSERT_TRUE(input) << name;
    EXPECT_EQ(input->spec().get_string_attribute("DateTime"), "") << name;
  }
}

TEST_F(IoTest, FloatIntoPngIsRefusedAndWritesNothing) {
  cv::Mat image(4, 4, CV_32FC1, cv::Scalar(0.5));
  EXPECT_THROW(WriteImage(dir_ / "x.png", image, PixelType::kFloat), InputError);
  EXPECT_EQ(FileCount(), 0u);
}

TEST_F(IoTest, MissingImageNamesTheFile) {
  try {
    ReadImage(dir_ / "missing.png");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("missing.png"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("no such file"), std::string::npos);
  }
}

TEST_F(IoTest, JsonErrorsNameFileAndField) {
  const fs::path file = dir_ / "bad.json";
  WriteTextFileAtomic(file, "{\"views\": [ {\"fx\": \"abc\"} ");
  try {
    ReadJsonFile(file);
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("bad.json: invalid JSON at byte"), std::string::npos);
  }
  WriteTextFileAtomic(file, "{\"fx\": 1e999}");
  EXPECT_THROW(ReadJsonFile(file), InputError);  // a number out of double's range
  const nlohmann::json value = nlohmann::json::parse(R"({"views": [{"fx": "abc", "n": 2.5}]})");
  const std::string where = IndexName(FieldName("f.json: ", "views"), 0);
  EXPECT_EQ(where, "f.json: views[0]");
  try {
    RequireFiniteNumber(RequireField(value["views"][0], "fx", where), FieldName(where, "fx"));
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "f.json: views[0].fx: expected a finite number, got \"abc\"");
  }
  EXPECT_THROW(RequireField(value["views"][0], "fy", where), InputError);
  EXPECT_THROW(RequireInt(value["views"][0]["n"], "n"), InputError);
  EXPECT_THROW(RequireArray(value["views"], "views", 2), InputError);
  EXPECT_DOUBLE_EQ(RequireFiniteNumber(value["views"][0]["n"], "n"), 2.5);
  EXPECT_THROW(RequireFiniteNumber(nlohmann::json(std::numeric_limits<double>::infinity()), "x"),
               InputError);
}

}  // namespace
}  // namespace rayspace::io
