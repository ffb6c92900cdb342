#include "depth/fill.h"

#include <gtest/gtest.h>

#include "depth/depth_range.h"

namespace rayspace::depth {
namespace {

// Two surfaces side by side: depth 10 where grey 0.2 (x < 50), depth 20 where
// grey 0.8 (x >= 50); confidence 1 everywhere.
ConsistentDepth TwoSurfaces(cv::Mat& grey) {
  grey = cv::Mat(60, 100, CV_32FC1, cv::Scalar(0.2f));
  grey.colRange(50, 100).setTo(0.8f);
  ConsistentDepth d{cv::Mat(60, 100, CV_32FC1, cv::Scalar(10.0f)),
                    cv::Mat(60, 100, CV_32FC1, cv::Scalar(1.0f))};
  d.depth.colRange(50, 100).setTo(20.0f);
  return d;
}

TEST(FillSmallHoles, AHoleAcrossAnEdgeTakesTheDepthOfTheSideItsGreyMatches) {
  cv::Mat grey;
  ConsistentDepth d = TwoSurfaces(grey);
  d.depth(cv::Rect(45, 20, 10, 6)).setTo(0.0f);  // 60 px, 1 % of the image
  d.confidence(cv::Rect(45, 20, 10, 6)).setTo(0.0f);
  const cv::Mat sweep(60, 100, CV_32FC1, cv::Scalar(0));  // nothing measured
  FillOptions options;
  options.max_hole_share = 0.02;
  const ConsistentDepth filled = FillSmallHoles(d, sweep, grey, options);
  for (int y = 20; y < 26; ++y) {
    for (int x = 45; x < 55; ++x) {
      EXPECT_EQ(filled.depth.at<float>(y, x), x < 50 ? 10.0f : 20.0f) << x << "," << y;
      EXPECT_EQ(filled.confidence.at<float>(y, x), 0.5f);
    }
  }
  // Known pixels are unchanged.
  EXPECT_EQ(
      cv::countNonZero(filled.depth(cv::Rect(0, 0, 100, 20)) != d.depth(cv::Rect(0, 0, 100, 20))),
      0);
}

TEST(FillSmallHoles, KeepsTheSweepDepthWhereItAgreesAndLeavesLargeHoles) {
  cv::Mat grey;
  ConsistentDepth d = TwoSurfaces(grey);
  d.depth(cv::Rect(10, 10, 4, 4)).setTo(0.0f);    // small: 16 px
  d.depth(cv::Rect(60, 10, 30, 30)).setTo(0.0f);  // large: 900 px, 15 %
  cv::Mat sweep(60, 100, CV_32FC1, cv::Scalar(0));
  sweep(cv::Rect(10, 10, 4, 4)).setTo(10.1f);  // agrees within 2 %
  sweep.at<float>(10, 10) = 13.0f;             // does not
  FillOptions options;
  options.max_hole_share = 0.02;
  const ConsistentDepth filled = FillSmallHoles(d, sweep, grey, options);
  EXPECT_EQ(filled.depth.at<float>(10, 10), 10.0f);
  EXPECT_EQ(filled.depth.at<float>(11, 11), 10.1f);
  EXPECT_EQ(cv::countNonZero(filled.depth(cv::Rect(60, 10, 30, 30))), 0);
}

// between_known: a hole is closed between its rims; a surface is not extended
// past its outline.
TEST(FillSmallHoles, BetweenKnownClosesHolesButDoesNotGrowASurface) {
  const cv::Mat grey(60, 100, CV_32FC1, cv::Scalar(0.5f));
  const cv::Mat sweep(60, 100, CV_32FC1, cv::Scalar(0));
  FillOptions options;
  options.max_hole_share = 1;
  options.between_known = true;
  // An isolated known blob in an unknown map: left as it is.
  ConsistentDepth blob{cv::Mat(60, 100, CV_32FC1, cv::Scalar(0)),
                       cv::Mat(60, 100, CV_32FC1, cv::Scalar(0))};
  blob.depth(cv::Rect(40, 20, 10, 10)).setTo(7.0f);
  blob.confidence(cv::Rect(40, 20, 10, 10)).setTo(1.0f);
  const ConsistentDepth kept = FillSmallHoles(blob, sweep, grey, options);
  EXPECT_EQ(cv::countNonZero(kept.depth), 100);
  // Without it the blob spreads over its surroundings.
  options.between_known = false;
  EXPECT_GT(cv::countNonZero(FillSmallHoles(blob, sweep, grey, options).depth), 1000);
  options.between_known = true;
  // A large hole (40 % of the image) inside a known frame: closed.
  ConsistentDepth framed{cv::Mat(60, 100, CV_32FC1, cv::Scalar(9.0f)),
                         cv::Mat(60, 100, CV_32FC1, cv::Scalar(1.0f))};
  framed.depth(cv::Rect(10, 5, 80, 50)).setTo(0.0f);
  const ConsistentDepth closed = FillSmallHoles(framed, sweep, grey, options);
  EXPECT_EQ(cv::countNonZero(closed.depth != 9.0f), 0);
  // A hole open to the right border: its pixels with known depth on both sides
  // along some axis (here the vertical one) are filled, all of them here.
  ConsistentDepth open = framed;
  open.depth = framed.depth.clone();
  open.depth(cv::Rect(10, 5, 90, 50)).setTo(0.0f);
  EXPECT_EQ(cv::countNonZero(FillSmallHoles(open, sweep, grey, options).depth != 9.0f), 0);
}

TEST(RangeFromPoints, ExtendsOverADenseClusterBeyondTheQuantileButNotOverOutliers) {
  calib::Camera camera;
  camera.width = 100;
  camera.height = 100;
  camera.intrinsics = {100, 100, 49.5, 49.5, 0, {}};
  std::vector<Eigen::Vector3d> points;
  const auto at_inverse = [&](double inverse) { points.emplace_back(0, 0, 1 / inverse); };
  // The ground and low buildings, 50..80 m: 9800 points uniform in inverse depth.
  for (int i = 0; i < 9800; ++i) at_inverse(1.0 / 80 + (1.0 / 50 - 1.0 / 80) * i / 9799);
  // A tall building beyond the 98 % quantile, dense (1.5 % of the points, 2e-5 apart
  // in inverse depth, up to z = 43.5 m); 5 sparse outliers far behind everything.
  for (int i = 1; i <= 150; ++i) at_inverse(1.0 / 50 + 2e-5 * i);
  for (int i = 0; i < 5; ++i) points.emplace_back(0, 0, 200 + 100.0 * i);
  const std::optional<DepthRange> range =
      RangeFromPoints(camera, points, DepthRange{1, 1e6}, 0.02, 0, 20, 0.005);
  ASSERT_TRUE(range);
  EXPECT_NEAR(range->near, 1 / (1.0 / 50 + 3e-3), 1e-6);  // the tall building is in
  EXPECT_NEAR(range->far, 80, 1e-6);                      // the outliers are not
  // Without the extension the quantile cuts the building off.
  const std::optional<DepthRange> cut =
      RangeFromPoints(camera, points, DepthRange{1, 1e6}, 0.02, 0, 20, 0);
  ASSERT_TRUE(cut);
  EXPECT_GT(cut->near, 49);
}

}  // namespace
}  // namespace rayspace::depth
