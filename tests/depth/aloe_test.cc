// Real photographs: the Middlebury aloe stereo pair shipped by opencv-doc
// (aloeL.jpg, aloeR.jpg: 1282x1110, rectified; aloeGT.png: the left view's
// disparity in pixels, 0 = unknown; measured for this test: the PNG values are
// full-resolution disparities, scale 1, see docs/depth.md).
//
// The pair becomes a two-view sequence of parallel cameras (focal length f,
// baseline b along camera x, equal principal points), so that a depth z is the
// disparity f b / z; `rayspace depth` estimates it at half resolution.
#include <filesystem>

#include <gtest/gtest.h>

#include "depth/estimate.h"
#include "io/image_io.h"
#include "tests/depth/test_util.h"

namespace rayspace::depth {
namespace {

namespace fs = std::filesystem;

const fs::path kData = "/usr/share/doc/opencv-doc/examples/data";
constexpr double kFocal = 1000, kBaseline = 1;

struct AloeResult {
  double bad_share = 0;      // GT pixels whose disparity is off by > 2 px or missing
  double bad_estimated = 0;  // the same among the pixels with an estimate
  double coverage = 0;
};

AloeResult RunAloe(const DepthOptions& options) {
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kUnordered;
  for (const char* name : {"aloeL.jpg", "aloeR.jpg"}) {
    const io::ImageHeader header = io::ReadImageHeader(kData / name);
    calib::View view;
    view.id = fs::path(name).stem().string();
    view.image = kData / name;
    view.camera.width = header.width;
    view.camera.height = header.height;
    view.camera.intrinsics = {kFocal, kFocal, (header.width - 1) / 2.0, (header.height - 1) / 2.0,
                              0,      {}};
    view.camera.world_from_cam.translation() =
        Eigen::Vector3d(sequence.views.empty() ? 0 : kBaseline, 0, 0);
    sequence.views.push_back(view);
  }
  const DepthEstimate estimate = EstimateDepth(sequence, options);
  const cv::Mat truth = io::ReadImage(kData / "aloeGT.png", io::PixelType::kUint8);
  const cv::Mat& depth = estimate.views[0].depth;
  EXPECT_EQ(truth.size(), depth.size());
  int64_t known = 0, estimated = 0, bad = 0, bad_estimated = 0;
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      const double gt = truth.at<uint8_t>(y, x);
      if (gt <= 0) continue;
      ++known;
      const double z = depth.at<float>(y, x);
      if (!(z > 0)) {
        ++bad;
        continue;
      }
      ++estimated;
      if (std::abs(kFocal * kBaseline / z - gt) > 2) {
        ++bad;
        ++bad_estimated;
      }
    }
  }
  AloeResult r;
  r.bad_share = static_cast<double>(bad) / known;
  r.bad_estimated = static_cast<double>(bad_estimated) / std::max<int64_t>(1, estimated);
  r.coverage = static_cast<double>(estimated) / known;
  std::cout << "aloe: bad > 2 px " << r.bad_share << " (estimated pixels only " << r.bad_estimated
            << "), coverage " << r.coverage << "\n";
  return r;
}

TEST(EstimateDepth, MiddleburyAloePair) {
  ASSERT_TRUE(fs::exists(kData / "aloeGT.png")) << "install opencv-doc (scripts/install-deps.sh)";
  DepthOptions options;
  options.scale = 0.5;
  options.smoothing = 0;  // a photograph: band-limited by its lens (docs/depth.md)
  options.quiet = true;
  const AloeResult r = RunAloe(options);
  // Measured (docs/depth.md): 5.3 % of the estimated pixels off by more than 2 px,
  // 23.8 % of all ground-truth pixels (missing estimates counted as errors),
  // coverage 80.5 %. Bounds with a little headroom.
  EXPECT_LE(r.bad_estimated, 0.06);
  EXPECT_LE(r.bad_share, 0.26);
  EXPECT_GE(r.coverage, 0.78);
}

}  // namespace
}  // namespace rayspace::depth
