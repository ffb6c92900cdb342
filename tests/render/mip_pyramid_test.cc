// MipPyramid: levels by hand (2x2 means, odd sizes repeating the border), the
// pixel-centre mapping between levels, the blend between two levels, and the
// footprint of an affine map.
#include "render/mip_pyramid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace rayspace::render {
namespace {

// An RGB image whose three channels hold `grey`.
std::vector<uint8_t> Grey(const std::vector<int>& grey) {
  std::vector<uint8_t> rgb;
  for (int v : grey) rgb.insert(rgb.end(), 3, static_cast<uint8_t>(v));
  return rgb;
}

TEST(MipPyramid, LevelsAreRoundedTwoByTwoMeansWithTheBorderRepeated) {
  // 3 x 2: level 1 is 2 x 1 (the last column repeated), level 2 is 1 x 1.
  const std::vector<uint8_t> rgb = Grey({0, 10, 100,  //
                                         20, 31, 200});
  const MipPyramid pyramid(rgb.data(), 3, 2);
  ASSERT_EQ(pyramid.LevelCount(), 3);
  const MipLevel level1 = pyramid.Level(1);
  ASSERT_EQ(level1.width, 2);
  ASSERT_EQ(level1.height, 1);
  EXPECT_EQ(level1.rgb[0], (0 + 10 + 20 + 31 + 2) / 4);       // 15.25 -> 15
  EXPECT_EQ(level1.rgb[3], (100 + 100 + 200 + 200 + 2) / 4);  // 150
  const MipLevel level2 = pyramid.Level(2);
  ASSERT_EQ(level2.width, 1);
  ASSERT_EQ(level2.height, 1);
  EXPECT_EQ(level2.rgb[0], (15 + 150 + 15 + 150 + 2) / 4);  // 82.5 -> 83 (rows repeated)
  EXPECT_EQ(pyramid.Level(7).rgb, level2.rgb);              // clamped to the last level
  EXPECT_EQ(pyramid.Level(0).rgb, rgb.data());              // level 0 is the image itself
  const std::vector<uint8_t> one = Grey({7});
  EXPECT_EQ(MipPyramid(one.data(), 1, 1).LevelCount(), 1);
}

TEST(MipPyramid, LevelPositionsKeepThePixelCentres) {
  // A horizontal ramp 0, 8, 16, ... on 64 x 4: level L pixel x is the mean of
  // level-0 pixels 2^L x .. 2^L (x + 1) - 1, so its centre is level-0 position
  // 2^L x + (2^L - 1) / 2, and bilinear reproduces the ramp's value there.
  std::vector<int> grey;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 64; ++x) grey.push_back(4 * x);
  }
  const std::vector<uint8_t> rgb = Grey(grey);
  const MipPyramid pyramid(rgb.data(), 64, 4);
  for (double level : {1.0, 2.0}) {
    const MipBlend blend = BlendFor(pyramid, level);
    EXPECT_EQ(blend.coarse_weight, 0.0f);
    for (double x : {10.0, 17.25, 30.5}) {
      const float want = static_cast<float>(4 * x / 255);
      EXPECT_NEAR(SampleMip(scene::Interpolation::kBilinear, blend, x, 1.5)[0], want, 0.6 / 255)
          << level << " " << x;
    }
  }
  // Halfway between levels 1 and 2: their mean.
  const MipBlend half = BlendFor(pyramid, 1.5);
  EXPECT_FLOAT_EQ(half.coarse_weight, 0.5f);
  const double x = 20.3;
  const float fine = SampleMip(scene::Interpolation::kBilinear, BlendFor(pyramid, 1), x, 1)[0];
  const float coarse = SampleMip(scene::Interpolation::kBilinear, BlendFor(pyramid, 2), x, 1)[0];
  EXPECT_NEAR(SampleMip(scene::Interpolation::kBilinear, half, x, 1)[0], 0.5f * (fine + coarse),
              1e-6);
  // Just above level 0: level 0 through the same kernel, nearly unblended.
  const MipBlend just = BlendFor(pyramid, 1e-9);
  EXPECT_EQ(just.fine.rgb, rgb.data());
  EXPECT_NEAR(SampleMip(scene::Interpolation::kBilinear, just, x, 1)[0],
              BilinearRgb8(rgb.data(), 64, 4, x, 1)[0], 1e-6);
}

TEST(MipPyramid, FootprintIsTheLargerSingularValue) {
  EXPECT_DOUBLE_EQ(LargerSingularValue(Eigen::Matrix2d::Identity() * 3), 3);
  Eigen::Matrix2d stretch;
  stretch << 0.5, 0, 0, 4;  // anisotropic: the longer axis
  EXPECT_DOUBLE_EQ(LargerSingularValue(stretch), 4);
  // Invariant under rotations on either side.
  const double a = 0.7;
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  EXPECT_NEAR(LargerSingularValue(r * stretch * r.transpose()), 4, 1e-12);
  Eigen::Matrix2d shear;
  shear << 1, 1, 0, 1;  // singular values (sqrt 5 +- 1) / 2
  EXPECT_NEAR(LargerSingularValue(shear), (std::sqrt(5.0) + 1) / 2, 1e-12);
  EXPECT_EQ(MipLevelFor(1), 0);
  EXPECT_EQ(MipLevelFor(0.3), 0);
  EXPECT_EQ(MipLevelFor(std::nan("")), 0);
  EXPECT_DOUBLE_EQ(MipLevelFor(4), 2);
  // The rounding of a map's footprint reads one level, not a blend.
  EXPECT_EQ(MipLevelFor(1 + 1e-14), 0);
  EXPECT_EQ(MipLevelFor(4 * (1 + 1e-14)), 2);
  EXPECT_EQ(MipLevelFor(4 * (1 - 1e-14)), 2);
  EXPECT_NEAR(MipLevelFor(4 * (1 + 1e-6)), 2 + 1e-6 / std::log(2.0), 1e-12);
}

}  // namespace
}  // namespace rayspace::render
