#include "glc/project.h"

#include <gtest/gtest.h>

#include <random>

#include "glc/classify.h"
#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::PointLineDistance;
using testing::RandomGlc;
using testing::RandomSimilarity;
using testing::Transformed;

// Away from the roots the 2x2 solve loses at most a few digits.
constexpr double kRoundTripTolerance = 1e-8;

Eigen::Vector3d PointOnRay(const Glc& glc, const Eigen::Vector4d& stuv, double z_frame) {
  const Eigen::Vector2d xy = stuv.tail<2>() + z_frame * (stuv.head<2>() - stuv.tail<2>());
  return WorldFromFrame(glc.frame, Eigen::Vector3d(xy.x(), xy.y(), z_frame));
}

TEST(ProjectTest, RoundTripForEveryType) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (GlcType type : kAllGlcTypes) {
    if (type == GlcType::kEpi) continue;
    for (int trial = 0; trial < 100; ++trial) {
      Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      if (trial % 3 == 0) glc = Transformed(glc, RandomSimilarity(rng, trial % 4 ? 1e-3 : 1e3));
      const Classification c = Classify(glc);
      const double a = unit(rng), b = unit(rng);
      double z = 3 * unit(rng);
      // Keep away from the degenerate depths.
      bool near_root = false;
      for (int r = 0; r < c.root_count; ++r) near_root |= std::abs(z - c.roots[r]) < 0.05;
      if (near_root) continue;
      const Eigen::Vector3d point = PointOnRay(glc, RayAt(glc, a, b), z);
      const std::optional<Projection> p = Project(glc, point);
      ASSERT_TRUE(p.has_value()) << ToString(type);
      EXPECT_NEAR(p->a, a, kRoundTripTolerance * 10) << ToString(type);
      EXPECT_NEAR(p->b, b, kRoundTripTolerance * 10) << ToString(type);
      const double scale = glc.frame.spacing * (1 + std::abs(z)) * 10;
      EXPECT_LT(PointLineDistance(point, p->ray), kRoundTripTolerance * scale);
      // The ray is the GLC's ray at (a, b).
      const Ray expected = FromTwoPlane(glc.frame, RayAt(glc, p->a, p->b));
      EXPECT_LT((expected.origin - p->ray.origin).norm(), 1e-12 * scale);
    }
  }
}

TEST(ProjectTest, ArbitraryPointsLieOnTheirRay) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Glc glc = RandomGlc(GlcType::kBilinear, rng, false);
    const Eigen::Vector3d point(5 * unit(rng), 5 * unit(rng), 5 * unit(rng));
    const std::optional<Projection> p = Project(glc, point);
    if (!p) continue;  // a bilinear camera has no degenerate depth, but be safe
    EXPECT_LT(PointLineDistance(point, p->ray), 1e-8 * (1 + point.norm()));
  }
}

TEST(ProjectTest, PointsOnTheSingularSetHaveNoUniqueRay) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    for (GlcType type : {GlcType::kPinhole, GlcType::kXslit, GlcType::kPushbroom,
                         GlcType::kPencil}) {
      const Glc glc = RandomGlc(type, rng, true);
      const Classification c = Classify(glc);
      if (c.center) {
        EXPECT_FALSE(Project(glc, *c.center).has_value());
        // Off the centre, at its depth: no ray reaches it either.
        EXPECT_FALSE(Project(glc, *c.center + Eigen::Vector3d(0.3, -0.2, 0)).has_value());
      }
      for (const Line& slit : c.slits) {
        const Eigen::Vector3d on_slit = slit.point + 2 * unit(rng) * slit.direction;
        EXPECT_FALSE(Project(glc, on_slit).has_value()) << ToString(type);
      }
    }
  }
  // EPI: the triangle is a segment at every depth.
  const Glc epi = RandomGlc(GlcType::kEpi, rng, true);
  EXPECT_FALSE(Project(epi, Eigen::Vector3d(0.1, 0.7, 0.3)).has_value());
}

}  // namespace
}  // namespace rayspace::glc
