// Algorithm 1 (paper sec. 4.3): distances to the non-overlapped parts and the
// normalised weights, worked by hand.
#include "mosaic/ray_blending.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace rayspace::mosaic {
namespace {

using Polygon = OverlapGeometry::Polygon;

Polygon Rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// A = [0,10]^2, B = [6,16] x [0,10]: overlap x in [6,10]; E_A = x <= 6, E_B = x >= 10.
TEST(OverlapGeometry, DistancesToExclusivePartsOfTwoRectangles) {
  const OverlapGeometry geometry({Rect(0, 0, 10, 10), Rect(6, 0, 16, 10)});
  EXPECT_TRUE(geometry.HasExclusivePart(0));
  EXPECT_TRUE(geometry.HasExclusivePart(1));
  EXPECT_NEAR(geometry.DistanceToExclusive(0, {8, 5}), 2.0, 1e-12);
  EXPECT_NEAR(geometry.DistanceToExclusive(1, {8, 5}), 2.0, 1e-12);
  EXPECT_NEAR(geometry.DistanceToExclusive(0, {7, 5}), 1.0, 1e-12);
  EXPECT_NEAR(geometry.DistanceToExclusive(1, {7, 5}), 3.0, 1e-12);
  // On the shared (collinear) top edge inside the overlap: still 2 and 2, not 0.
  EXPECT_NEAR(geometry.DistanceToExclusive(0, {8, 0}), 2.0, 1e-12);
  EXPECT_NEAR(geometry.DistanceToExclusive(1, {8, 0}), 2.0, 1e-12);
  // On the boundary of B's exclusive part (A's right edge): B's distance is 0.
  EXPECT_NEAR(geometry.DistanceToExclusive(1, {10, 3}), 0.0, 1e-12);
}

TEST(OverlapGeometry, FragmentInsideAnotherHasNoExclusivePart) {
  const OverlapGeometry geometry({Rect(0, 0, 10, 10), Rect(2, 2, 4, 4)});
  EXPECT_TRUE(geometry.HasExclusivePart(0));
  EXPECT_FALSE(geometry.HasExclusivePart(1));
  EXPECT_TRUE(std::isinf(geometry.DistanceToExclusive(1, {3, 3})));
  // A's exclusive part is A minus the small square: its boundary is 1 px away.
  EXPECT_NEAR(geometry.DistanceToExclusive(0, {3, 3.5}), 0.5, 1e-12);
}

TEST(OverlapGeometry, RotatedTriangleOverlap) {
  // Triangle T and square S overlapping at a corner; distances are to segments.
  const OverlapGeometry geometry({{{0, 0}, {10, 0}, {0, 10}}, Rect(2, 2, 12, 12)});
  // Point (3, 3) in both. E_S boundary near it: T's hypotenuse x + y = 10 inside S
  // gives distance |3 + 3 - 10| / sqrt 2.
  EXPECT_NEAR(geometry.DistanceToExclusive(1, {3, 3}), 4 / std::sqrt(2.0), 1e-12);
  // E_T boundary near it: S's left edge x = 2 and bottom edge y = 2: distance 1.
  EXPECT_NEAR(geometry.DistanceToExclusive(0, {3, 3}), 1.0, 1e-12);
}

TEST(BlendWeights, InverseDistanceNormalised) {
  const std::vector<double> two = {2.0, 2.0};
  auto w = BlendWeights(two);
  EXPECT_DOUBLE_EQ(w[0], 0.5);
  EXPECT_DOUBLE_EQ(w[1], 0.5);
  const std::vector<double> skewed = {1.0, 3.0};
  w = BlendWeights(skewed);
  EXPECT_NEAR(w[0], 0.75, 1e-15);  // d_B / (d_A + d_B)
  EXPECT_NEAR(w[1], 0.25, 1e-15);
  const std::vector<double> three = {1.0, 2.0, 4.0};
  w = BlendWeights(three);
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-15);
  EXPECT_NEAR(w[0] / w[1], 2.0, 1e-12);
  EXPECT_NEAR(w[1] / w[2], 2.0, 1e-12);
}

TEST(BlendWeights, OnExclusivePartTakesThatFragmentExactly) {
  const std::vector<double> d = {3.0, 0.0, 1.0};
  const auto w = BlendWeights(d);
  EXPECT_EQ(w[0], 0.0);
  EXPECT_EQ(w[1], 1.0);
  EXPECT_EQ(w[2], 0.0);
}

TEST(BlendWeights, FragmentsWithoutExclusivePart) {
  const double inf = INFINITY;
  const std::vector<double> one_inf = {2.0, inf};
  auto w = BlendWeights(one_inf);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_EQ(w[1], 0.0);
  const std::vector<double> all_inf = {inf, inf, inf, inf};
  w = BlendWeights(all_inf);
  for (double x : w) EXPECT_DOUBLE_EQ(x, 0.25);
}

}  // namespace
}  // namespace rayspace::mosaic
