// `rayspace depth` end to end: outputs, the input left alone, one-line errors with
// nothing written.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "calib/sequence.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/depth/test_util.h"

namespace rayspace::depth {
namespace {

namespace fs = std::filesystem;

int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// Nothing at `out` and no staging folder beside it.
void ExpectNothingWritten(const fs::path& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  for (const auto& entry : fs::directory_iterator(out.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".partial-"), std::string::npos)
        << entry.path();
  }
}

void ExpectInputError(const testing::CommandResult& run, const std::string& part) {
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_EQ(Lines(run.err), 1) << run.err;
  EXPECT_EQ(run.err.rfind("rayspace: error: ", 0), 0u) << run.err;
  EXPECT_NE(run.err.find(part), std::string::npos) << run.err;
}

TEST(DepthCli, WritesMapsAndSequenceAndLeavesTheInputAlone) {
  testing::TempDir dir;
  const calib::Sequence input = testing::SynthesizeCityFlight(dir / "seq", 160, 120, 4, 20);
  const fs::path views = dir / "seq/views.json";
  const std::string before = testing::ReadWholeFile(views);
  const std::string image_before = testing::ReadWholeFile(input.views[0].image);
  const testing::CommandResult run = testing::Rayspace(
      dir, "depth '" + views.string() + "' -o '" + (dir / "out").string() + "' -q -j 2");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(run.err, "");
  EXPECT_EQ(testing::ReadWholeFile(views), before);
  EXPECT_EQ(testing::ReadWholeFile(input.views[0].image), image_before);

  // views.json: relative paths, the images where they were, depth and confidence set.
  const nlohmann::json json = io::ReadJsonFile(dir / "out/views.json");
  EXPECT_EQ(json["views"][0]["image"], "../seq/images/000000.png");
  EXPECT_EQ(json["views"][0]["depth"], "depth/000000.exr");
  EXPECT_EQ(json["views"][0]["confidence"], "confidence/000000.exr");
  const calib::Sequence output = calib::LoadSequence(dir / "out/views.json");
  ASSERT_EQ(output.views.size(), input.views.size());
  for (size_t i = 0; i < output.views.size(); ++i) {
    EXPECT_EQ(output.views[i].image, input.views[i].image);
    ASSERT_TRUE(output.views[i].depth && output.views[i].confidence);
    const cv::Mat depth = io::ReadImage(*output.views[i].depth, io::PixelType::kFloat);
    EXPECT_EQ(depth.type(), CV_32FC1);
    EXPECT_GT(cv::countNonZero(depth > 0), depth.total() / 4) << i;
  }
  EXPECT_TRUE(fs::exists(dir / "out/report.json"));
  ExpectNothingWritten(dir / "absent");  // and no staging folder left

  // Same bytes for one thread.
  const testing::CommandResult single = testing::Rayspace(
      dir, "depth '" + views.string() + "' -o '" + (dir / "out1").string() + "' -q -j 1");
  ASSERT_EQ(single.code, 0) << single.err;
  for (const char* file : {"depth/000001.exr", "confidence/000002.exr", "views.json"}) {
    EXPECT_EQ(testing::ReadWholeFile(dir / "out" / file),
              testing::ReadWholeFile(dir / "out1" / file))
        << file;
  }

  // A non-empty output folder is refused.
  const testing::CommandResult again = testing::Rayspace(
      dir, "depth '" + views.string() + "' -o '" + (dir / "out").string() + "' -q");
  ExpectInputError(again, "not empty");
}

// A sequence file with the given cameras and blank images.
fs::path WriteSequence(const testing::TempDir& dir, const std::vector<calib::Camera>& cameras) {
  calib::Sequence sequence;
  sequence.views = calib::ViewsForCameras(cameras, dir.path(), false);
  for (const calib::View& view : sequence.views) {
    io::WriteImage(view.image,
                   cv::Mat(view.camera.height, view.camera.width, CV_8UC3, cv::Scalar(90, 120, 60)),
                   io::PixelType::kUint8);
  }
  calib::SaveSequence(sequence, dir / "views.json");
  return dir / "views.json";
}

calib::Camera Nadir(double x) {
  calib::Camera camera;
  camera.width = 64;
  camera.height = 48;
  camera.intrinsics = {50, 50, 31.5, 23.5, 0, {}};
  camera.world_from_cam = calib::LookAt({x, 0, 80}, {0, 0, -1}, {0, 1, 0});
  return camera;
}

TEST(DepthCli, OneViewIsAnInputError) {
  testing::TempDir dir;
  const fs::path views = WriteSequence(dir, {Nadir(0)});
  const fs::path out = dir / "out";
  ExpectInputError(
      testing::Rayspace(dir, "depth '" + views.string() + "' -o '" + out.string() + "'"),
      "at least 2 views");
  ExpectNothingWritten(out);
}

TEST(DepthCli, ViewsThatShareNoFieldOfViewAreAnInputError) {
  testing::TempDir dir;
  calib::Camera up = Nadir(5);
  up.world_from_cam = calib::LookAt({5, 0, 80}, {0, 0, 1}, {0, 1, 0});  // looks at the sky
  const fs::path views = WriteSequence(dir, {Nadir(0), up});
  const fs::path out = dir / "out";
  ExpectInputError(
      testing::Rayspace(dir, "depth '" + views.string() + "' -o '" + out.string() + "'"),
      "shares no field of view");
  ExpectNothingWritten(out);
}

TEST(DepthCli, EmptyOrNanDepthRangeIsAnInputError) {
  testing::TempDir dir;
  const fs::path views = WriteSequence(dir, {Nadir(0), Nadir(5)});
  const fs::path out = dir / "out";
  for (const std::string range : {"10 5", "10 10", "-1 5", "nan 10", "5 inf"}) {
    SCOPED_TRACE(range);
    ExpectInputError(testing::Rayspace(dir, "depth '" + views.string() + "' -o '" + out.string() +
                                                "' --depth-range " + range),
                     "--depth-range");
    ExpectNothingWritten(out);
  }
}

TEST(DepthCli, UnreadableImageIsAnInputError) {
  testing::TempDir dir;
  const fs::path views = WriteSequence(dir, {Nadir(0), Nadir(5)});
  {
    std::ofstream broken(dir / "images/000001.png", std::ios::binary | std::ios::trunc);
    broken << "not a png";
  }
  const fs::path out = dir / "out";
  ExpectInputError(
      testing::Rayspace(dir, "depth '" + views.string() + "' -o '" + out.string() + "'"),
      "000001.png");
  ExpectNothingWritten(out);
}

TEST(DepthCli, BadKnobsAreInputErrors) {
  testing::TempDir dir;
  const fs::path views = WriteSequence(dir, {Nadir(0), Nadir(5)});
  const fs::path out = dir / "out";
  for (const auto& [args, part] :
       std::vector<std::pair<std::string, std::string>>{{"--window 4", "--window"},
                                                        {"--neighbours 0", "--neighbours"},
                                                        {"--hypotheses 2", "--hypotheses"},
                                                        {"--scale 0", "--scale"},
                                                        {"--consistency 1.5", "--consistency"}}) {
    SCOPED_TRACE(args);
    ExpectInputError(
        testing::Rayspace(dir, "depth '" + views.string() + "' -o '" + out.string() + "' " + args),
        part);
    ExpectNothingWritten(out);
  }
}

}  // namespace
}  // namespace rayspace::depth
