// Checkerboard calibration on real images no one here made: OpenCV's own
// left01..left14.jpg (opencv-doc; left10 is not shipped) against OpenCV's own
// result for them, left_intrinsics.yml (computed with a fixed aspect ratio).
#include "calib/checkerboard.h"

#include <map>

#include <gtest/gtest.h>

#include "base/error.h"
#include "calib/opencv_yaml.h"
#include "tests/calib/test_util.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

const fs::path kData = "/usr/share/doc/opencv-doc/examples/data";

std::vector<fs::path> LeftImages() {
  std::vector<fs::path> images;
  for (int i = 1; i <= 14; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "left%02d.jpg", i);
    if (fs::exists(kData / name)) images.push_back(kData / name);
  }
  return images;
}

#define REQUIRE_OPENCV_DOC()                                                            \
  if (!fs::exists(kData / "left_intrinsics.yml") || LeftImages().size() < 3)            \
  GTEST_SKIP() << kData                                                                 \
               << "/left*.jpg and left_intrinsics.yml missing: install the opencv-doc " \
                  "package (scripts/install-deps.sh does)"

CheckerboardOptions LeftOptions() {
  CheckerboardOptions options;
  options.images = LeftImages();
  options.board_width = 9;
  options.board_height = 6;
  options.square_size = 0.025;
  options.fix_aspect_ratio = true;  // as left_intrinsics.yml ("flags: 2", aspectRatio 1)
  options.aspect_ratio = 1;
  return options;
}

TEST(Checkerboard, MatchesOpenCvsOwnCalibration) {
  REQUIRE_OPENCV_DOC();
  const OpenCvIntrinsics reference = ReadOpenCvIntrinsics(kData / "left_intrinsics.yml");
  const CheckerboardOptions options = LeftOptions();
  const CheckerboardResult result = CalibrateCheckerboard(options);
  // All 13 shipped images show the board (the reference used 13 frames too).
  EXPECT_EQ(result.sequence.views.size(), options.images.size());
  EXPECT_TRUE(result.rejected.empty());
  EXPECT_EQ(result.camera.width, 640);
  EXPECT_EQ(result.camera.height, 480);
  const Intrinsics& in = result.camera.intrinsics;
  const Intrinsics& ref = reference.intrinsics;
  // Tolerances: the reference came from an older OpenCV (different corner
  // refinement and solver details); we measured fx 536.11 vs 535.92, cx 342.37 vs
  // 342.28, cy 235.60 vs 235.57. 1 px on f and 1 px on the principal point is
  // well inside the calibration's own uncertainty, and far below what a wrong
  // flag, board size or pixel convention gives (several px).
  EXPECT_NEAR(in.fx, ref.fx, 1.0);
  EXPECT_DOUBLE_EQ(in.fx, in.fy);  // fixed aspect ratio 1
  EXPECT_NEAR(in.cx, ref.cx, 1.0);
  EXPECT_NEAR(in.cy, ref.cy, 1.0);
  ASSERT_EQ(in.distortion.size(), 5u);
  EXPECT_NEAR(in.distortion[0], ref.distortion[0], 0.01);  // k1 -0.2653 vs -0.2664
  EXPECT_NEAR(in.distortion[1], ref.distortion[1], 0.03);  // k2 -0.045 vs -0.039
  EXPECT_NEAR(in.distortion[2], ref.distortion[2], 5e-4);  // p1
  EXPECT_NEAR(in.distortion[3], ref.distortion[3], 5e-4);  // p2
  EXPECT_NEAR(in.distortion[4], ref.distortion[4], 0.05);  // k3 0.250 vs 0.238
  // RMS: 0.409 px vs the reference's 0.393 px.
  EXPECT_NEAR(result.rms_px, 0.3926, 0.05);
  // left02 is the worst view in both (reference 1.18 px).
  const auto worst = std::max_element(result.view_rms_px.begin(), result.view_rms_px.end());
  EXPECT_EQ(result.sequence.views[worst - result.view_rms_px.begin()].id, "left02.jpg");
  // Every camera is above the board (world z up, board on z = 0), looks down at
  // it, and sees all four outer inner-corners.
  for (const View& view : result.sequence.views) {
    EXPECT_GT(CameraCenter(view.camera).z(), 0) << view.id;
    EXPECT_LT(OpticalAxis(view.camera).z(), 0) << view.id;
    for (const Eigen::Vector3d& corner :
         {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0, -0.125, 0),
          Eigen::Vector3d(0.2, -0.125, 0)}) {
      EXPECT_TRUE(WorldToPixel(view.camera, corner)) << view.id;
    }
  }

  // Outputs: a sequence file that loads with its images checked, and OpenCV YAML.
  testing::TempDir dir;
  WriteCalibration(result, options, dir / "cam.json");
  const Sequence loaded = LoadSequence(dir / "cam.json");
  EXPECT_EQ(loaded.views.size(), result.sequence.views.size());
  EXPECT_NEAR(loaded.metadata["calibration"]["rms_px"].get<double>(), result.rms_px, 1e-12);
  WriteCalibration(result, options, dir / "cam.yml");
  const OpenCvIntrinsics yml = ReadOpenCvIntrinsics(dir / "cam.yml");
  EXPECT_EQ(yml.intrinsics.fx, in.fx);
  EXPECT_EQ(yml.intrinsics.distortion, in.distortion);
  cv::FileStorage storage((dir / "cam.yml").string(), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(storage["flags"]), 2);  // CALIB_FIX_ASPECT_RATIO, as the reference
  EXPECT_EQ(static_cast<int>(storage["nframes"]), 13);
  EXPECT_THROW(WriteCalibration(result, options, dir / "cam.txt"), InputError);
}

TEST(Checkerboard, RejectsViewsAndSaysWhy) {
  REQUIRE_OPENCV_DOC();
  testing::TempDir dir;
  CheckerboardOptions options = LeftOptions();
  // A view without a 9x6 board (OpenCV's right.jpg), a file that is not an image,
  // and a reprojection-error cut that removes left02 (1.2 px).
  options.images.push_back(kData / "right.jpg");
  testing::WriteText(dir / "notes.png", "not an image");
  options.images.push_back(dir / "notes.png");
  options.max_view_rms_px = 0.8;
  const CheckerboardResult result = CalibrateCheckerboard(options);
  std::map<std::string, std::string> reasons;
  for (const auto& r : result.rejected) reasons[r.image.filename().string()] = r.reason;
  ASSERT_EQ(reasons.size(), 3u);
  EXPECT_CONTAINS(reasons["left02.jpg"], "reprojection RMS 1.2");
  EXPECT_CONTAINS(reasons["right.jpg"], "no 9x6 board found");
  EXPECT_CONTAINS(reasons["notes.png"], "cannot read");
  EXPECT_EQ(result.sequence.views.size(), LeftImages().size() - 1);
  EXPECT_LT(result.rms_px, 0.35);
  for (double e : result.view_rms_px) EXPECT_LT(e, 0.8);
}

TEST(Checkerboard, BadInput) {
  CheckerboardOptions options;
  EXPECT_THROW(CalibrateCheckerboard(options), InputError);  // no images
  options.images = {"/nonexistent.png"};
  options.board_width = 1;
  EXPECT_THROW(CalibrateCheckerboard(options), InputError);
  options.board_width = 9;
  options.square_size = 0;
  EXPECT_THROW(CalibrateCheckerboard(options), InputError);
  options.square_size = 0.025;
  options.distortion_terms = 6;
  EXPECT_THROW(CalibrateCheckerboard(options), InputError);
  options.distortion_terms = 5;
  // Too few boards: the message lists the rejected views and why.
  try {
    CalibrateCheckerboard(options);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_CONTAINS(error.what(), "need at least 3 views");
    EXPECT_CONTAINS(error.what(), "nonexistent.png: cannot read");
  }
  EXPECT_THROW(ExpandImagePatterns({"/nonexistent/*.jpg"}), InputError);
  EXPECT_THROW(ExpandImagePatterns({"/nonexistent.jpg"}), InputError);
}

TEST(Checkerboard, ExpandsGlobsSorted) {
  REQUIRE_OPENCV_DOC();
  const auto files =
      ExpandImagePatterns({(kData / "left1*.jpg").string(), (kData / "left01.jpg").string()});
  ASSERT_GE(files.size(), 2u);
  EXPECT_EQ(files.front().filename(), "left01.jpg");
  EXPECT_TRUE(std::is_sorted(files.begin(), files.end()));
}

}  // namespace
}  // namespace rayspace::calib
