// `rayspace calib ...` end to end: exit codes, one-line errors, no partial output.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "base/error.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "calib/show.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/calib/test_util.h"
#include "tests/run_rayspace.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

using CommandResult = test_support::RayspaceRun;

CommandResult Rayspace(const testing::TempDir& dir, const std::string& args) {
  return test_support::RunRayspace(args, dir.path());
}

int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(CalibCli, PathShowAndPlot) {
  testing::TempDir dir;
  const fs::path views = dir / "flight/views.json";
  CommandResult run =
      Rayspace(dir, "calib path flight --frames 4 --pitch 60 --width 320 --height 240 -q -o '" +
                        views.string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  const Sequence sequence = LoadSequence(views, {.check_files = false});
  ASSERT_EQ(sequence.views.size(), 4u);
  EXPECT_EQ(sequence.views[0].image, (dir.path() / "flight/images/000000.png").lexically_normal());
  EXPECT_EQ(sequence.metadata["generator"]["shape"], "line");

  run = Rayspace(
      dir, "calib show '" + views.string() + "' --plot '" + (dir / "plot.png").string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_CONTAINS(run.out, "views: 4");
  EXPECT_CONTAINS(run.out, "look direction below horizon [deg]: 60.0");
  const io::ImageHeader header = io::ReadImageHeader(dir / "plot.png");
  EXPECT_EQ(header.width, 1200);
  EXPECT_EQ(header.height, 600);
}

TEST(CalibCli, ExamplesAreWhatTheGeneratorWrites) {
  // examples/sequences/*.json were written by these commands; they must not rot.
  testing::TempDir dir;
  const fs::path examples = fs::path(RAYSPACE_SOURCE_DIR) / "examples/sequences";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"flight_example.json", "calib path flight --frames 5 --depth --width 320 --height 240"},
      {"turntable_example.json",
       "calib path turntable --frames 8 --radius 4 --elevation 25 --width 320 --height 240"}};
  for (const auto& [name, args] : cases) {
    SCOPED_TRACE(name);
    const CommandResult run = Rayspace(dir, args + " -o '" + (dir / name).string() + "'");
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_EQ(io::ReadJsonFile(dir / name), io::ReadJsonFile(examples / name));
  }
}

TEST(CalibCli, BadInputIsOneLineExitTwoNoOutput) {
  testing::TempDir dir;
  const fs::path out = dir / "views.json";
  for (const std::string& args : {
           std::string("calib path turntable --elevation 95 -o '") + out.string() + "'",
           std::string("calib path flight --shape waypoints --waypoint 0,0,80 -o '") +
               out.string() + "'",
           std::string("calib import --colmap '") + RAYSPACE_SOURCE_DIR +
               "/tests/data/calib/colmap_text' -o '" + out.string() + "'",
           std::string("calib import --nerf '") + (dir / "absent.json").string() + "' -o '" +
               out.string() + "'",
           std::string("calib checkerboard --images '") + (dir / "*.jpg").string() + "' -o '" +
               (dir / "cam.yml").string() + "'",
           std::string("calib show '") + (dir / "absent.json").string() + "'",
       }) {
    SCOPED_TRACE(args);
    const CommandResult run = Rayspace(dir, args);
    EXPECT_EQ(run.code, 2);
    EXPECT_EQ(Lines(run.err), 1) << run.err;
    EXPECT_EQ(run.err.rfind("rayspace: error: ", 0), 0u) << run.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir / "cam.yml"));
  }
}

TEST(Show, SummaryAndPlot) {
  TurntableOptions options;
  options.frame_count = 12;
  options.center = {1, 2, 3};
  const Sequence sequence = MakeTurntableSequence(options, "/data", false);
  const std::string summary = SummarizeSequence(sequence);
  EXPECT_CONTAINS(summary, "kind: turntable");
  EXPECT_CONTAINS(summary, "views: 12");
  EXPECT_CONTAINS(summary, "radius 4.698");  // 5 cos(20 deg)
  EXPECT_CONTAINS(summary, "optical axis to centre 0.000000");
  const cv::Mat plot = PlotSequence(sequence, {.panel_size = 200});
  ASSERT_EQ(plot.type(), CV_8UC3);
  EXPECT_EQ(plot.cols, 400);
  EXPECT_EQ(plot.rows, 200);
  // Both panels have drawing in them (not all white).
  for (int panel = 0; panel < 2; ++panel) {
    cv::Mat gray;
    cv::Mat roi = plot(cv::Rect(panel * 200 + 5, 30, 190, 140));
    int inked = 0;
    for (int y = 0; y < roi.rows; ++y) {
      for (int x = 0; x < roi.cols; ++x)
        inked += roi.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255);
    }
    EXPECT_GT(inked, 100) << "panel " << panel;
  }
  EXPECT_THROW(PlotSequence(Sequence{}), InputError);
}

}  // namespace
}  // namespace rayspace::calib
