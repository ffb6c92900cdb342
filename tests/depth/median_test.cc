#include "depth/median.h"

#include <gtest/gtest.h>

namespace rayspace::depth {
namespace {

// Two surfaces side by side: depth 10 for x < 50, depth 20 for x >= 50;
// confidence 1 everywhere.
ConsistentDepth TwoSurfaces() {
  ConsistentDepth d{cv::Mat(60, 100, CV_32FC1, cv::Scalar(10.0f)),
                    cv::Mat(60, 100, CV_32FC1, cv::Scalar(1.0f))};
  d.depth.colRange(50, 100).setTo(20.0f);
  return d;
}

TEST(MedianFilterDepth, AnIsolatedWrongDepthTakesTheDepthAroundIt) {
  ConsistentDepth d = TwoSurfaces();
  d.depth(cv::Rect(20, 30, 2, 2)).setTo(14.0f);  // a speck matched at a wrong depth
  d.depth.at<float>(10, 80) = 35.0f;
  const ConsistentDepth out = MedianFilterDepth(d);
  EXPECT_EQ(out.depth.at<float>(30, 20), 10.0f);
  EXPECT_EQ(out.depth.at<float>(31, 21), 10.0f);
  EXPECT_EQ(out.depth.at<float>(10, 80), 20.0f);
  EXPECT_EQ(out.confidence.at<float>(10, 80), 1.0f);  // known: its own confidence
}

TEST(MedianFilterDepth, AStraightDepthEdgeStaysWhereItIs) {
  const ConsistentDepth d = TwoSurfaces();
  const ConsistentDepth out = MedianFilterDepth(d);
  EXPECT_EQ(cv::countNonZero(out.depth != d.depth), 0);
}

TEST(MedianFilterDepth, TheRimOfAHoleIsFilledAndItsInteriorStaysUnknown) {
  ConsistentDepth d = TwoSurfaces();
  const cv::Rect hole(10, 10, 30, 30);
  d.depth(hole).setTo(0.0f);
  d.confidence(hole).setTo(0.0f);
  d.confidence(cv::Rect(0, 0, 50, 10)).setTo(0.5f);  // the known side above the hole
  MedianOptions options;
  options.radius = 2;             // 5 x 5 = 25 px
  options.min_known_share = 0.2;  // 5 known fill an unknown pixel
  const ConsistentDepth out = MedianFilterDepth(d, options);
  // One row into the hole the window has 10 known pixels, two rows in 5: filled,
  // with half the mean confidence of the known ones.
  for (int y : {10, 11}) {
    EXPECT_EQ(out.depth.at<float>(y, 25), 10.0f) << y;
    EXPECT_FLOAT_EQ(out.confidence.at<float>(y, 25), 0.25f) << y;
  }
  // Three rows in, none: unknown, as is the middle.
  EXPECT_EQ(out.depth.at<float>(12, 25), 0.0f);
  EXPECT_EQ(out.confidence.at<float>(12, 25), 0.0f);
  EXPECT_EQ(out.depth.at<float>(25, 25), 0.0f);
  // Next to the left side (x = 8, 9 known; confidence 1), one column in: filled.
  EXPECT_EQ(out.depth.at<float>(25, 10), 10.0f);
  EXPECT_FLOAT_EQ(out.confidence.at<float>(25, 10), 0.5f);
  // With a share the rim does not reach (13 of 25), it stays unknown.
  options.min_known_share = 0.5;
  EXPECT_EQ(MedianFilterDepth(d, options).depth.at<float>(10, 25), 0.0f);
}

TEST(MedianFilterDepth, ByDefaultNoUnknownPixelIsFilled) {
  ConsistentDepth d = TwoSurfaces();
  d.depth.at<float>(30, 20) = 0.0f;  // a one-pixel hole: 80 of its 81 neighbours known
  d.confidence.at<float>(30, 20) = 0.0f;
  const ConsistentDepth out = MedianFilterDepth(d);
  EXPECT_EQ(out.depth.at<float>(30, 20), 0.0f);
  EXPECT_EQ(out.confidence.at<float>(30, 20), 0.0f);
  EXPECT_EQ(out.depth.at<float>(30, 21), 10.0f);
}

TEST(MedianFilterDepth, AnUnknownMapStaysUnknown) {
  const ConsistentDepth d{cv::Mat(20, 30, CV_32FC1, cv::Scalar(0.0f)),
                          cv::Mat(20, 30, CV_32FC1, cv::Scalar(0.0f))};
  const ConsistentDepth out = MedianFilterDepth(d);
  EXPECT_EQ(cv::countNonZero(out.depth), 0);
  EXPECT_EQ(cv::countNonZero(out.confidence), 0);
}

}  // namespace
}  // namespace rayspace::depth
