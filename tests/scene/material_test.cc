// Procedural and image albedo: hand-worked values, coverage fractions, wrapping.
#include <gtest/gtest.h>

#include <cmath>

#include "scene/scene.h"

namespace rayspace::scene {
namespace {

const Eigen::Vector3f kBase(0.9f, 0.8f, 0.7f), kAccent(0.1f, 0.2f, 0.3f);

Material Make(Pattern pattern, double period, double duty = 0.5) {
  Material m;
  m.pattern = pattern;
  m.base_rgb = kBase;
  m.accent_rgb = kAccent;
  m.period = period;
  m.duty = duty;
  m.seed = 42;
  return m;
}

// Fraction of a regular n x n grid of uv samples over [0, extent)^2 in accent.
double AccentFraction(const Material& m, double extent, int n = 400) {
  int accent = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d uv((i + 0.5) * extent / n, (j + 0.5) * extent / n);
      accent += EvaluateAlbedo(m, uv) == m.accent_rgb;
    }
  }
  return static_cast<double>(accent) / (n * n);
}

TEST(MaterialTest, CheckerAndStripesByHand) {
  const Material checker = Make(Pattern::kChecker, 2.0);  // squares of side 1
  EXPECT_EQ(EvaluateAlbedo(checker, {0.5, 0.5}), kBase);
  EXPECT_EQ(EvaluateAlbedo(checker, {1.5, 0.5}), kAccent);
  EXPECT_EQ(EvaluateAlbedo(checker, {1.5, 1.5}), kBase);
  EXPECT_EQ(EvaluateAlbedo(checker, {-0.5, 0.5}), kAccent);  // continues below zero
  const Material stripes = Make(Pattern::kStripes, 1.0, 0.3);
  EXPECT_EQ(EvaluateAlbedo(stripes, {0.2, 7}), kAccent);
  EXPECT_EQ(EvaluateAlbedo(stripes, {0.4, 7}), kBase);
  EXPECT_NEAR(AccentFraction(stripes, 10), 0.3, 0.01);
  // Grid lines of width 0.1 in both directions: 1 - 0.9^2 = 0.19.
  EXPECT_NEAR(AccentFraction(Make(Pattern::kGrid, 1.0, 0.1), 10), 0.19, 0.01);
}

TEST(MaterialTest, GlyphsAndWindowsHaveDetailAndAreSeeded) {
  const Material glyphs = Make(Pattern::kGlyphs, 1.0);
  const double ink = AccentFraction(glyphs, 20);
  EXPECT_GT(ink, 0.1);   // text-like: a fair amount of ink ...
  EXPECT_LT(ink, 0.45);  // ... on paper
  Material other = glyphs;
  other.seed = 43;
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d uv(0.013 * i, 0.37 * i);
    differ += EvaluateAlbedo(glyphs, uv) != EvaluateAlbedo(other, uv);
  }
  EXPECT_GT(differ, 100);
  // Facade (period 3 m, duty 0.5): glass at bay fraction [0.25, 0.75] x floor
  // fraction [0.25, 0.8], a frame 0.04 wide around it.
  const Material windows = Make(Pattern::kWindows, 3.0, 0.5);
  EXPECT_EQ(EvaluateAlbedo(windows, {0.1, 0.1}), kBase);           // wall between windows
  EXPECT_EQ(EvaluateAlbedo(windows, {0.69, 1.5}), 0.35f * kBase);  // frame, left of the glass
  const Eigen::Vector3f glass = EvaluateAlbedo(windows, {1.2, 1.5});
  EXPECT_NE(glass, kBase);
}

TEST(MaterialTest, ImageTextureIsBilinearWithRepeat) {
  // 2x2 texture; texel (i, j) centre at uv ((i + 0.5) / 2, 1 - (j + 0.5) / 2).
  auto image = std::make_shared<cv::Mat>(2, 2, CV_32FC3);
  image->at<cv::Vec3f>(0, 0) = {1, 0, 0};  // top-left
  image->at<cv::Vec3f>(0, 1) = {0, 1, 0};  // top-right
  image->at<cv::Vec3f>(1, 0) = {0, 0, 1};  // bottom-left
  image->at<cv::Vec3f>(1, 1) = {1, 1, 1};  // bottom-right
  Material m;
  m.pattern = Pattern::kImage;
  m.image = image;
  EXPECT_TRUE(EvaluateAlbedo(m, {0.25, 0.75}).isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(EvaluateAlbedo(m, {0.75, 0.75}).isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(EvaluateAlbedo(m, {0.25, 0.25}).isApprox(Eigen::Vector3f(0, 0, 1)));
  // Midway between the top texels: their average.
  EXPECT_TRUE(EvaluateAlbedo(m, {0.5, 0.75}).isApprox(Eigen::Vector3f(0.5, 0.5, 0)));
  // The centre: the average of all four.
  EXPECT_TRUE(EvaluateAlbedo(m, {0.5, 0.5}).isApprox(Eigen::Vector3f(0.5, 0.5, 0.5)));
  // Repeat: uv + (3, -2) is the same point; the seam at u = 0 blends the
  // right column into the left one.
  EXPECT_TRUE(EvaluateAlbedo(m, {3.25, -1.25}).isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(EvaluateAlbedo(m, {0.0, 0.75}).isApprox(Eigen::Vector3f(0.5, 0.5, 0)));
}

}  // namespace
}  // namespace rayspace::scene
